// Reading gyro logs in CSV: a header line, then one row per sample, comma-separated, with
// optional RFC 4180 quoting. Internal to driftflow (the tool and the file source); not installed.
//
// Threading: a CsvReader is used by one thread at a time. Lifetime: the fields of a CsvRow
// point into its own `text` and stay valid until the row is reused.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <driftflow/export.h>

DRIFTFLOW_INTERNAL_BEGIN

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
  // The line's length in bytes when it was longer than any row can be (ReaderOptions::
  // max_line_bytes): then `text` holds only its start, `fields` is empty, and the rest of the
  // line was read past, never held. 0 for every other row.
  std::uint64_t overlong = 0;
  // Why the line could not be split into fields (without ReaderOptions::strict): then `fields`
  // is empty. "" for every other row.
  std::string malformed;
};

// The line ends in a file plus one: an upper bound on its rows (the header, blank and comment
// lines are among them), read in 1 MiB blocks. Throws driftflow::Error when it cannot be read.
std::uint64_t count_lines(const std::string& path);

// Splits `row.text` into `row.fields` at `delimiter`. Returns false and sets `error` for an
// unterminated quote or text after a closing quote.
bool split(Row& row, std::string& error, char delimiter = ',');

// Parses a number: optional spaces, an optional sign, decimal or exponent notation, or nan/inf
// (any case). Returns nullopt for anything else, including an empty field.
std::optional<double> parse_number(std::string_view text);

// Appends the shortest text that reads back as exactly `v` ("nan" for NaN).
void append_number(std::string& out, double v);
// The same with at most `digits` significant digits (trailing zeros dropped, as printf's %g).
void append_number(std::string& out, double v, int digits);

// A field as written to a CSV file: quoted (with "" for ") when it holds the delimiter, a
// quote, a line break, or leading or trailing spaces or tabs; as it is otherwise.
std::string quote(std::string_view field, char delimiter = ',');

struct ReaderOptions {
  char delimiter = ',';
  std::string comment;  // lines starting with it (after spaces) are not rows; "" = none
  // Throw for a row whose field count differs from the header's (true), or hand it back with
  // its fields as they are and let the caller decide (false).
  bool strict = true;
  // A reader of a pipe waiting for data returns as at the end when this is set.
  const std::atomic<bool>* stop = nullptr;
  // No row is longer than this, or than 16 times the header line: a longer line is read past
  // (Row::overlong), so that memory stays bounded whatever the file holds.
  std::size_t max_line_bytes = std::size_t{1} << 20;
};

class Reader {
 public:
  // Opens the file and reads the header line (comment and blank lines before it are skipped).
  // Throws driftflow::Error naming the file when it cannot be opened, has no header, or its
  // header cannot be split.
  explicit Reader(std::string path, ReaderOptions options = {});
  ~Reader();
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  const std::string& path() const { return path_; }
  const std::vector<std::string>& header() const { return header_; }
  // The header line as read (without a byte-order mark or line ending).
  const std::string& header_text() const { return header_text_; }
  // Index of the named column, or -1.
  int column(std::string_view name) const;
  // The header name closest to `name` (edit distance), for "did you mean" messages.
  std::string nearest(std::string_view name) const;

  // Reads the next data row into `row`, skipping (and counting) blank and comment lines.
  // Returns false at the end of the file. In strict mode, throws driftflow::Error naming file
  // and line for a row that cannot be split (an unterminated quote, text after a closing
  // quote), a row whose number of fields differs from the header's or a line longer than any
  // row can be. Without strict, such a row comes back with Row::malformed or Row::overlong set,
  // for the caller to handle as a bad row. A quoted field never spans lines: a line is a row.
  // Lines end in LF, CR LF or CR alone (old Mac files), whichever the header line ends in.
  bool next(Row& row);

  // Whether next() can give a row without waiting longer than `timeout_ms`: true for a regular
  // file, and for a stream (a pipe, a FIFO, a terminal) with a line read, at its end, or when
  // bytes come within that time. A stream's rows then go on as they come.
  bool ready(int timeout_ms);
  bool regular() const { return regular_; }
  std::uint64_t blank_lines() const { return blank_; }
  std::uint64_t comment_lines() const { return comments_; }
  // May be read from another thread while the reader reads (for progress).
  std::uint64_t bytes_read() const { return bytes_.load(std::memory_order_relaxed); }
  char delimiter() const { return options_.delimiter; }

  // Why a row with Row::overlong set is not a row, for messages.
  std::string overlong_message(std::uint64_t bytes) const;

  // "FILE:LINE:COL" for messages.
  std::string where(std::size_t line, std::size_t column = 0) const;

 private:
  // The next line into `text`; sets overlong_ (and keeps only the line's start) for one longer
  // than max_line_.
  bool read_line(std::string& text);
  void settle_eol();
  void read_header();
  bool skippable(const std::string& text);

  std::string path_;
  ReaderOptions options_;
  int fd_ = -1;
  bool regular_ = true;    // a regular file (not a pipe or a device)
  std::vector<char> buf_;  // [begin_, end_) read and not yet taken
  std::size_t begin_ = 0, end_ = 0;
  bool eof_ = false;
  char eol_ = '\n';         // '\r' for a file whose lines end in CR alone
  bool eol_known_ = false;  // settled on the first line end seen
  bool in_header_ = false;  // an overlong header line is not read past
  std::size_t max_line_ = 0;
  std::uint64_t overlong_ = 0;
  std::vector<std::string> header_;
  std::string header_text_;
  std::size_t line_ = 0;
  std::uint64_t blank_ = 0, comments_ = 0;
  std::atomic<std::uint64_t> bytes_{0};
};

}  // namespace driftflow::csv

DRIFTFLOW_INTERNAL_END
