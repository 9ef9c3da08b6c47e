// Fuzz target: the CSV reader of the file source (csv::Reader, split, parse_number,
// append_number, quote) and the excerpt of input text in messages.
//
// Input: one byte of reader options (delimiter, comment, strict, line limit), then the file.
// Invariants, beyond "no crash, no sanitizer report, only driftflow::Error thrown":
// - a number read and written back reads back as the same number;
// - a field written with quote() and split again is the same one field;
// - a row's text holds no newline; an overlong row has no fields and keeps at most 256 bytes;
// - an excerpt shows no control byte and stays short.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <unistd.h>

#include <driftflow/error.hpp>

#include "engine/text.hpp"
#include "fuzz_input.hpp"
#include "source_file/csv.hpp"

using namespace driftflow;

namespace {

// The reader reads files: each input is written to one file of this process, in memory where
// the system has a folder for that.
const std::string& scratch() {
  static const std::string path = [] {
    namespace fs = std::filesystem;
    const fs::path dir =
        fs::is_directory("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
    return (dir / ("driftflow-fuzz-csv-" + std::to_string(::getpid()) + ".csv")).string();
  }();
  static const fuzz::RemovedAtExit cleanup{path};
  return path;
}

void check_field(std::string_view text, char delimiter) {
  if (const auto v = csv::parse_number(text)) {
    std::string s;
    csv::append_number(s, *v);
    const auto back = csv::parse_number(s);
    if (!back || !(*back == *v || (std::isnan(*back) && std::isnan(*v)))) {
      fuzz::broken("number '" + std::string(text) + "' written as '" + s + "' does not read back");
    }
  }
  if (delimiter == ',') {
    csv::Row row;
    row.text = csv::quote(text);
    std::string error;
    if (!csv::split(row, error, ',') || row.fields.size() != 1 || row.fields[0].text != text) {
      fuzz::broken("field '" + excerpt(text) + "' quoted as '" + excerpt(row.text) +
                   "' does not split back to itself");
    }
  }
  const std::string e = excerpt(text);
  for (char c : e) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7F)
      fuzz::broken("excerpt with a control byte");
  }
  if (e.size() > 4 * 48 + 32) fuzz::broken("excerpt of " + std::to_string(e.size()) + " bytes");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::FuzzInput in(data, size);
  const std::uint8_t o = in.byte();
  csv::ReaderOptions options;
  options.delimiter = ",;\t|"[o & 3];
  options.comment = (o & 4) ? "#" : "";
  options.strict = (o & 8) != 0;
  options.max_line_bytes = std::size_t{64} << ((o >> 4) & 7);
  const std::string_view file = in.rest();
  {
    std::FILE* f = std::fopen(scratch().c_str(), "wb");
    if (!f) fuzz::broken("cannot write " + scratch());
    std::fwrite(file.data(), 1, file.size(), f);
    std::fclose(f);
  }
  try {
    csv::Reader reader(scratch(), options);
    for (const std::string& h : reader.header()) check_field(h, options.delimiter);
    csv::Row row;
    while (reader.next(row)) {
      if (row.text.find('\n') != std::string::npos) fuzz::broken("a row's text holds a newline");
      if (row.overlong > 0) {
        if (!row.fields.empty() || row.text.size() > 256)
          fuzz::broken("an overlong row kept too much");
        continue;
      }
      if (options.strict && row.fields.size() != reader.header().size()) {
        fuzz::broken("a strict reader gave a row of the wrong width");
      }
      for (const csv::Field& f : row.fields) check_field(f.text, options.delimiter);
    }
    if (reader.bytes_read() > file.size()) fuzz::broken("more bytes read than the file has");
  } catch (const Error&) {
    // A refusal with its reason: what the reader is for.
  }
  return 0;
}
