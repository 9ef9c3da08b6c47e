#include "input.hpp"

#include <algorithm>

#include <driftflow/error.hpp>

#include "source_file/csv.hpp"

namespace driftflow::cli {

namespace {

std::string header_list(const std::vector<std::string>& header) {
  std::string s;
  for (std::size_t i = 0; i < header.size(); ++i) s += (i ? ", " : "") + header[i];
  return s;
}

}  // namespace

std::string Input::where(std::size_t row, const std::string& column) const {
  // Appended piece by piece: GCC 12 warns (-Wrestrict, a false positive) on chained operator+.
  std::string s = path;
  s += ':';
  s += std::to_string(line_numbers.at(row));
  const auto it = std::find(header.begin(), header.end(), column);
  if (it != header.end() && row < lines.size()) {
    csv::Row r;
    r.text = lines[row];
    std::string error;
    const auto k = static_cast<std::size_t>(it - header.begin());
    if (csv::split(r, error) && k < r.fields.size()) {
      s += ':';
      s += std::to_string(r.fields[k].column);
    }
  }
  return s;
}

Input read_input(const InputRequest& req) {
  csv::Reader reader(req.path);
  Input in;
  in.path = req.path;
  in.header = reader.header();
  in.header_text = reader.header_text();

  if (req.time_column == "none") {
    // no time column
  } else if (!req.time_column.empty()) {
    if (reader.column(req.time_column) < 0) {
      throw Error(req.path + ":1: no time column '" + req.time_column + "' (did you mean '" +
                  reader.nearest(req.time_column) +
                  "'?); the header has: " + header_list(in.header));
    }
    in.time_column = req.time_column;
  } else if (reader.column("t_s") >= 0) {
    in.time_column = "t_s";
  }
  in.columns = req.columns;
  if (in.columns.empty()) {
    for (const std::string& h : in.header) {
      if (h != in.time_column) in.columns.push_back(h);
    }
  }
  std::vector<int> index;
  for (const std::string& c : in.columns) {
    const int k = reader.column(c);
    if (k < 0) {
      throw Error(req.path + ":1: no column '" + c + "' (did you mean '" + reader.nearest(c) +
                  "'?); the header has: " + header_list(in.header));
    }
    // A name the header has twice cannot be chosen by name.
    const auto twice = std::find(in.header.begin() + k + 1, in.header.end(), c);
    if (twice != in.header.end()) {
      throw Error(req.path + ":1: the header names column '" + c + "' twice (fields " +
                  std::to_string(k + 1) + " and " + std::to_string(twice - in.header.begin() + 1) +
                  ")");
    }
    if (std::count(in.columns.begin(), in.columns.end(), c) > 1) {
      throw Error("column '" + c + "' is asked for more than once");
    }
    index.push_back(k);
  }
  const int time_index = in.time_column.empty() ? -1 : reader.column(in.time_column);
  in.values.resize(in.columns.size());

  csv::Row row;
  auto parse = [&](int k, const std::string& name) {
    const csv::Field& f = row.fields[static_cast<std::size_t>(k)];
    const auto v = csv::parse_number(f.text);
    if (!v) {
      throw Error(reader.where(row.line, f.column) + ": column '" + name + "': '" +
                  std::string(f.text) + "' is not a number");
    }
    return *v;
  };
  while (reader.next(row)) {
    if (req.max_rows > 0 && in.rows() == req.max_rows) {
      in.truncated = true;
      break;
    }
    for (std::size_t c = 0; c < index.size(); ++c)
      in.values[c].push_back(parse(index[c], in.columns[c]));
    if (time_index >= 0) in.time.push_back(parse(time_index, in.time_column));
    in.line_numbers.push_back(row.line);
    if (req.keep_lines) in.lines.push_back(row.text);
  }
  return in;
}

std::optional<double> median_step(const std::vector<double>& time) {
  std::vector<double> d;
  for (std::size_t i = 1; i < time.size(); ++i) {
    const double s = time[i] - time[i - 1];
    if (s > 0) d.push_back(s);
  }
  if (d.empty()) return std::nullopt;
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  return d[d.size() / 2];
}

}  // namespace driftflow::cli
