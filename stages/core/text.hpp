// Text for terminals: aligned tables and short numbers. Internal to the library and the tool.
//
// Threading: plain values and pure functions.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace driftflow {

// Columns of text, the first left-aligned and the rest right-aligned.
class Table {
 public:
  explicit Table(std::vector<std::string> header) : header_(std::move(header)) {}
  void add(std::vector<std::string> row) { rows_.push_back(std::move(row)); }
  std::string str() const;
  // The same as a Markdown table (the first column left-aligned, the rest right-aligned; '|'
  // in a cell escaped).
  std::string markdown() const;

 private:
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;
};

// The items with `sep` between them ("a, b, c").
std::string join(const std::vector<std::string>& items, const char* sep);

// A number with `digits` significant digits, or "-" when it is not finite.
std::string fmt(double v, int digits = 4);

// Input text as it may appear in a message: bytes that a terminal would not show as text
// (control bytes, bytes that are not UTF-8) as \xNN (tab, line feed and carriage return as \t,
// \n and \r), and at most about `max_chars` characters,
// then "... (N bytes)". A binary header or a 100 MB cell must not flood the terminal.
std::string excerpt(std::string_view text, std::size_t max_chars = 48);

// `pattern` with every `{key}` replaced by `value`, which must be able to stand for one part of
// a path: not empty, not "." or "..", no '/' and no control byte (a device named ".." from a file
// "...csv" would otherwise lead out of the folder given). Throws driftflow::Error naming the
// pattern and the value.
std::string expand_path_part(std::string pattern, const std::string& key, const std::string& value);

}  // namespace driftflow
