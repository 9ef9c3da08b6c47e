// Reading gyro logs in CSV: a header line, then one row per sample, comma-separated, with
// optional RFC 4180 quoting. Internal to driftflow (the tool and the file source); not installed.
//
// Threading: a CsvReader is used by one thread at a time. Lifetime: the fields of a CsvRow
// point into its own `text` and stay valid until the row is reused.
#pragma once

#include <cstddef>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace driftflow::csv {

struct Field {
  std::string_view text;  // unquoted content (quotes and escapes removed when there were any)
  std::size_t column;     // 1-based character position of the field in its line
};

struct Row {
  std::string text;      // the line as read, without its line ending
  std::size_t line = 0;  // 1-based line number in the file (the header is line 1)
  std::vector<Field> fields;
  std::string unquoted;  // storage for quoted fields, referenced by `fields`
};

// Splits `row.text` into `row.fields`. Returns false and sets `error` for an unterminated quote.
bool split(Row& row, std::string& error);

// Parses a number: optional spaces, an optional sign, decimal or exponent notation, or nan/inf
// (any case). Returns nullopt for anything else, including an empty field.
std::optional<double> parse_number(std::string_view text);

// Appends the shortest text that reads back as exactly `v` ("nan" for NaN).
void append_number(std::string& out, double v);

// A field as written to a CSV file: quoted (with "" for ") when it holds a comma, a quote, or
// leading or trailing spaces; as it is otherwise.
std::string quote(std::string_view field);

class Reader {
 public:
  // Opens the file and reads the header line. Throws driftflow::Error naming the file when it
  // cannot be opened, is empty, or its header cannot be split.
  explicit Reader(std::string path);

  const std::string& path() const { return path_; }
  const std::vector<std::string>& header() const { return header_; }
  // The header line as read (without a byte-order mark or line ending).
  const std::string& header_text() const { return header_text_; }
  // Index of the named column, or -1.
  int column(std::string_view name) const;
  // The header name closest to `name` (edit distance), for "did you mean" messages.
  std::string nearest(std::string_view name) const;

  // Reads the next data row into `row`, skipping blank lines. Returns false at the end of the
  // file. Throws driftflow::Error naming file and line for a row whose number of fields differs
  // from the header's, or an unterminated quote.
  bool next(Row& row);

  // "FILE:LINE:COL" for messages.
  std::string where(std::size_t line, std::size_t column = 0) const;

 private:
  std::string path_;
  std::ifstream in_;
  std::vector<std::string> header_;
  std::string header_text_;
  std::size_t line_ = 0;
};

}  // namespace driftflow::csv
