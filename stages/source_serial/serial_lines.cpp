#include "source_serial/serial_lines.hpp"

#include <cmath>

#include "source_file/csv.hpp"

namespace driftflow {

SerialLines::SerialLines(std::size_t fields, std::size_t line_max)
    : fields_(fields), line_max_(line_max) {
  values_.reserve(fields);
}

void SerialLines::restart(bool drop_first) {
  if (!line_.empty() || overlong_) ++cut_;  // the stream ended inside this line
  dropping_ = drop_first;
  overlong_ = false;
  ended_by_ = 0;
  line_.clear();
}

SerialLines::Got SerialLines::take(char c) {
  if (c != '\n' && c != '\r') {
    ended_by_ = 0;
    if (line_.size() < line_max_) {
      line_.push_back(c);
    } else {
      overlong_ = true;  // the rest of the line is let go: it is garbage whatever follows
    }
    return Got::nothing;
  }
  // The second half of "\r\n" or "\n\r" (a microcontroller's println may send either) ends
  // nothing; a lone '\r' ends a line as '\n' does.
  if (line_.empty() && !overlong_ && ended_by_ != 0 && ended_by_ != c) {
    ended_by_ = 0;
    return Got::nothing;
  }
  ended_by_ = c;
  const bool drop = dropping_;
  dropping_ = false;
  Got got = Got::nothing;
  if (!drop) {
    got = !overlong_ && parse() ? Got::row : Got::garbage;
  } else if (!line_.empty() || overlong_) {
    ++cut_;  // the stream began inside this line
  }
  line_.clear();
  overlong_ = false;
  return got;
}

std::uint64_t SerialLines::endings(std::string_view bytes) const {
  std::uint64_t n = 0;
  char before = ended_by_;
  for (const char c : bytes) {
    const bool end = c == '\n' || c == '\r';
    const bool pair = end && before != 0 && before != c;
    if (end && !pair) ++n;
    before = end && !pair ? c : 0;
  }
  return n;
}

bool SerialLines::parse() {
  if (line_.find_first_not_of(" \t") == std::string::npos) return false;
  csv::Row row;
  row.text = line_;
  std::string error;
  if (!csv::split(row, error) || row.fields.size() != fields_) return false;
  std::vector<double> v(fields_);
  for (std::size_t k = 0; k < fields_; ++k) {
    const auto x = csv::parse_number(row.fields[k].text);
    if (!x || !std::isfinite(*x)) return false;
    v[k] = *x;
  }
  values_ = std::move(v);
  row_ = line_;
  return true;
}

}  // namespace driftflow
