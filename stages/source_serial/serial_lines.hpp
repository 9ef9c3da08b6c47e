// The line parser of the serial source, apart from its device: bytes in, rows of numbers out.
// Internal to the library (and its fuzz target); not installed.
//
// Threading: a SerialLines belongs to one thread at a time. Lifetime: plain value.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <driftflow/export.h>

DRIFTFLOW_INTERNAL_BEGIN

namespace driftflow {

// Splits a byte stream into lines of `fields` comma-separated finite numbers. Anything else is a
// garbage line: empty or blank, with the wrong number of fields, a field that is not a finite
// number, an unterminated quote, or longer than `line_max` bytes (the rest of such a line is
// read past, never held). A line ends at '\n', '\r', "\r\n" or "\n\r" (the pair is one end).
class SerialLines {
 public:
  enum class Got { nothing, row, garbage };

  SerialLines(std::size_t fields, std::size_t line_max);

  // Starts a new stream, as after the device was (re)opened. With `drop_first`, the first line
  // is dropped: on a device or a pipe it may have begun before the stream was opened. A line
  // left unfinished by the stream before is dropped too. Both count as cut lines when they
  // held anything.
  void restart(bool drop_first);

  // One byte. `row` when it ended a valid line (line() and values() hold it until the next
  // row), `garbage` when it ended an invalid one.
  Got take(char c);

  const std::string& line() const { return row_; }
  const std::vector<double>& values() const { return values_; }
  // Lines dropped because the stream began or ended inside them (restart()).
  std::uint64_t cut_lines() const { return cut_; }
  // A line begun and not ended yet.
  bool pending() const { return !line_.empty() || overlong_; }
  // The line ends in `bytes` not yet taken, as take() would count them after what it took.
  std::uint64_t endings(std::string_view bytes) const;

 private:
  bool parse();

  std::size_t fields_, line_max_;
  std::string line_, row_;
  std::vector<double> values_;
  bool dropping_ = true, overlong_ = false;
  char ended_by_ = 0;  // the end of the line before, when nothing has come since
  std::uint64_t cut_ = 0;
};

}  // namespace driftflow

DRIFTFLOW_INTERNAL_END
