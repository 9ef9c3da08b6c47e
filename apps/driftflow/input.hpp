// Reading the tool's input: the chosen columns of a CSV file, every value checked.
//
// Threading: one thread. Lifetime: an Input owns all it read.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace driftflow::cli {

struct Input {
  std::string path;
  std::string header_text;                  // the header line as read
  std::vector<std::string> header;          // its column names
  std::vector<std::string> columns;         // the columns read, in the order asked for
  std::vector<std::vector<double>> values;  // values[c][row]
  std::vector<std::string> lines;           // each row's text (when kept)
  std::vector<std::size_t> line_numbers;    // each row's line in the file
  std::string time_column;                  // "" when there is none
  std::vector<double> time;                 // its values, when there is one
  bool truncated = false;                   // stopped at max_rows with rows left

  std::size_t rows() const { return line_numbers.size(); }
  // "FILE:LINE:COL" of the cell of `column` in data row `row`.
  std::string where(std::size_t row, const std::string& column) const;
};

struct InputRequest {
  std::string path;
  std::vector<std::string> columns;  // empty: every column but the time column
  std::string time_column;           // "" = "t_s" when the file has it; "none" = no time column
  std::size_t max_rows = 0;          // 0 = all
  bool keep_lines = false;           // keep each row's text, to copy it to an output
};

// Throws driftflow::Error naming file, line and column for a missing column (with the nearest
// name), a row whose field count differs from the header's, or a value that is not a number
// (NaN and Inf are numbers here: their meaning depends on where they are).
Input read_input(const InputRequest& request);

// The sample period from the time column: the median step, so a few irregular steps do not
// change it. nullopt when there is no time column or no positive step.
std::optional<double> median_step(const std::vector<double>& time);

}  // namespace driftflow::cli
