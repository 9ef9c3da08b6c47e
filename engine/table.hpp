// Text for terminals and Markdown: aligned tables and short numbers. Internal to the library and
// the tool.
//
// Threading: plain values and pure functions.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <driftflow/export.h>

DRIFTFLOW_INTERNAL_BEGIN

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

}  // namespace driftflow

DRIFTFLOW_INTERNAL_END
