// Fuzz target: the serial source's line parser (SerialLines), bytes as a device sends them.
//
// Input: the number of fields (1 to 8), the line limit (16 to 527 bytes), whether the first
// line is dropped, then the stream. Invariants: every line ending ('\n' or '\r'; "\r\n" and
// "\n\r" one ending each) is a row or a garbage line (but the dropped first one); a row has
// exactly its fields, all finite, and its text holds no line ending and fits the limit.
#include <cmath>
#include <string>

#include "fuzz_input.hpp"
#include "source_serial/serial_lines.hpp"

using driftflow::SerialLines;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::FuzzInput in(data, size);
  const std::size_t fields = 1 + in.byte() % 8;
  const std::size_t line_max = 16 + in.byte() * 2u + (in.byte() & 1u);
  const bool drop_first = (in.byte() & 1) != 0;
  SerialLines lines(fields, line_max);
  lines.restart(drop_first);
  std::size_t endings = 0, rows = 0, garbage = 0;
  char ended_by = 0;  // the byte before, when it ended a line
  for (const char c : in.rest()) {
    const bool end = c == '\n' || c == '\r';
    const bool pair = end && ended_by != 0 && ended_by != c;  // the second half of "\r\n"
    if (end && !pair) ++endings;
    ended_by = end && !pair ? c : 0;
    switch (lines.take(c)) {
      case SerialLines::Got::nothing:
        break;
      case SerialLines::Got::garbage:
        ++garbage;
        break;
      case SerialLines::Got::row: {
        ++rows;
        if (lines.values().size() != fields) fuzz::broken("a row of the wrong width");
        for (double v : lines.values()) {
          if (!std::isfinite(v)) fuzz::broken("a row with a value that is not finite");
        }
        const std::string& t = lines.line();
        if (t.find_first_of("\r\n") != std::string::npos) {
          fuzz::broken("a row's text holds its line ending");
        }
        if (t.size() > line_max) fuzz::broken("a row longer than the line limit");
        break;
      }
    }
  }
  const std::size_t counted = rows + garbage + (drop_first && endings > 0 ? 1 : 0);
  if (counted != endings) fuzz::broken("line endings and lines counted differ");
  return 0;
}
