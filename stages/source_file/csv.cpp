#include "source_file/csv.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fcntl.h>
#include <limits>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <driftflow/error.hpp>
#include <driftflow/registry.hpp>

namespace driftflow::csv {

namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const char x = a[i] >= 'A' && a[i] <= 'Z' ? static_cast<char>(a[i] - 'A' + 'a') : a[i];
    if (x != b[i]) return false;
  }
  return true;
}

}  // namespace

bool split(Row& row, std::string& error, char delimiter) {
  row.fields.clear();
  row.unquoted.clear();
  const std::string_view s = row.text;
  // Quoted fields are unescaped into `unquoted`; reserve so that views into it stay valid.
  row.unquoted.reserve(s.size());
  std::size_t i = 0;
  while (true) {
    const std::size_t start = i;
    std::size_t lead = i;
    while (lead < s.size() && s[lead] != delimiter && (s[lead] == ' ' || s[lead] == '\t')) ++lead;
    if (lead < s.size() && s[lead] == '"') {
      const std::size_t begin = row.unquoted.size();
      std::size_t j = lead + 1;
      bool closed = false;
      while (j < s.size()) {
        if (s[j] == '"') {
          if (j + 1 < s.size() && s[j + 1] == '"') {
            row.unquoted.push_back('"');
            j += 2;
            continue;
          }
          closed = true;
          ++j;
          break;
        }
        row.unquoted.push_back(s[j++]);
      }
      if (!closed) {
        error = "unterminated quote in the field at column " + std::to_string(lead + 1);
        return false;
      }
      row.fields.push_back(
          {std::string_view(row.unquoted).substr(begin, row.unquoted.size() - begin), lead + 1});
      while (j < s.size() && s[j] != delimiter && (s[j] == ' ' || s[j] == '\t')) ++j;
      if (j < s.size() && s[j] != delimiter) {
        error = "unexpected text after the closing quote at column " + std::to_string(j + 1);
        return false;
      }
      i = j;
    } else {
      std::size_t j = i;
      while (j < s.size() && s[j] != delimiter) ++j;
      row.fields.push_back({trim(s.substr(start, j - start)), start + 1});
      i = j;
    }
    if (i >= s.size()) break;
    ++i;  // the delimiter
  }
  return true;
}

std::optional<double> parse_number(std::string_view text) {
  text = trim(text);
  if (text.empty()) return std::nullopt;
  bool negative = false;
  if (text.front() == '+' || text.front() == '-') {
    negative = text.front() == '-';
    text.remove_prefix(1);
  }
  if (iequals(text, "nan")) return std::numeric_limits<double>::quiet_NaN();
  if (iequals(text, "inf") || iequals(text, "infinity")) {
    return negative ? -std::numeric_limits<double>::infinity()
                    : std::numeric_limits<double>::infinity();
  }
  if (text.empty() ||
      !(std::isdigit(static_cast<unsigned char>(text.front())) || text.front() == '.')) {
    return std::nullopt;
  }
  double v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (end != text.data() + text.size()) return std::nullopt;
  if (ec == std::errc::result_out_of_range) {
    // from_chars leaves v unchanged on overflow; a value beyond the double range is infinite,
    // one below it is a zero.
    v = std::strtod(std::string(text).c_str(), nullptr);
  } else if (ec != std::errc()) {
    return std::nullopt;
  }
  return negative ? -v : v;
}

void append_number(std::string& out, double v) {
  if (std::isnan(v)) {
    out += "nan";
    return;
  }
  char buf[32];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, end);
}

std::string quote(std::string_view field) {
  const bool needs = field.find_first_of(",\"\r\n") != std::string_view::npos ||
                     (!field.empty() && (field.front() == ' ' || field.back() == ' '));
  if (!needs) return std::string(field);
  std::string out = "\"";
  for (char c : field) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

Reader::Reader(std::string path, ReaderOptions options)
    : path_(std::move(path)), options_(std::move(options)) {
  fd_ = ::open(path_.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw Error("cannot open " + path_ + ": " + std::strerror(errno));
  struct stat st {};
  regular_ = ::fstat(fd_, &st) == 0 && S_ISREG(st.st_mode);
  if (regular_) ::posix_fadvise(fd_, 0, 0, POSIX_FADV_SEQUENTIAL);
  buf_.resize(1 << 16);
  Row row;
  bool found = false;
  while (read_line(row.text)) {
    ++line_;
    if (line_ == 1 && row.text.rfind("\xEF\xBB\xBF", 0) == 0) row.text.erase(0, 3);  // a BOM
    if (!skippable(row.text)) {
      found = true;
      break;
    }
  }
  if (!found) {
    throw Error(path_ + (line_ == 0 ? ": the file is empty (no header line)"
                                    : ": no header line, only blank or comment lines"));
  }
  std::string error;
  if (!split(row, error, options_.delimiter)) throw Error(where(line_) + ": " + error);
  for (const Field& f : row.fields) header_.emplace_back(f.text);
  header_text_ = row.text;
}

Reader::~Reader() {
  if (fd_ >= 0) ::close(fd_);
}

bool Reader::read_line(std::string& text) {
  while (true) {
    const char* from = buf_.data() + begin_;
    if (const void* nl = std::memchr(from, '\n', end_ - begin_)) {
      const auto n = static_cast<std::size_t>(static_cast<const char*>(nl) - from);
      text.assign(from, n);
      begin_ += n + 1;
      bytes_.fetch_add(n + 1, std::memory_order_relaxed);
      break;
    }
    if (eof_) {
      if (begin_ == end_) return false;
      text.assign(from, end_ - begin_);  // the last line, without its newline
      bytes_.fetch_add(end_ - begin_, std::memory_order_relaxed);
      begin_ = end_;
      break;
    }
    // Keep the part of a line read so far at the front; grow for a line longer than the buffer.
    if (begin_ > 0) {
      std::memmove(buf_.data(), buf_.data() + begin_, end_ - begin_);
      end_ -= begin_;
      begin_ = 0;
    }
    if (end_ == buf_.size()) buf_.resize(buf_.size() * 2);
    if (!regular_) {
      // A pipe may wait for its writer: wait in short steps, so that a stop is seen.
      pollfd p{fd_, POLLIN, 0};
      const int ready = ::poll(&p, 1, 100);
      if (options_.stop && options_.stop->load()) return false;
      if (ready == 0 || (ready < 0 && errno == EINTR)) continue;
    }
    const ssize_t n = ::read(fd_, buf_.data() + end_, buf_.size() - end_);
    if (n > 0) {
      end_ += static_cast<std::size_t>(n);
    } else if (n == 0) {
      eof_ = true;
    } else if (errno == EINTR) {
      if (options_.stop && options_.stop->load()) return false;
    } else {
      throw Error("reading " + path_ + " failed: " + std::strerror(errno));
    }
  }
  if (!text.empty() && text.back() == '\r') text.pop_back();
  return true;
}

bool Reader::skippable(const std::string& text) {
  if (trim(text).empty()) {
    ++blank_;
    return true;
  }
  if (!options_.comment.empty()) {
    std::string_view t = text;
    while (!t.empty() && (t.front() == ' ' || t.front() == '\t')) t.remove_prefix(1);
    if (t.rfind(options_.comment, 0) == 0) {
      ++comments_;
      return true;
    }
  }
  return false;
}

int Reader::column(std::string_view name) const {
  for (std::size_t i = 0; i < header_.size(); ++i) {
    if (header_[i] == name) return static_cast<int>(i);
  }
  return -1;
}

std::string Reader::nearest(std::string_view name) const {
  std::string best;
  std::size_t best_d = std::numeric_limits<std::size_t>::max();
  for (const std::string& h : header_) {
    const std::size_t d = edit_distance(name, h);
    if (d < best_d) {
      best_d = d;
      best = h;
    }
  }
  return best;
}

bool Reader::next(Row& row) {
  while (read_line(row.text)) {
    ++line_;
    if (skippable(row.text)) continue;
    row.line = line_;
    std::string error;
    if (!split(row, error, options_.delimiter)) throw Error(where(line_) + ": " + error);
    if (options_.strict && row.fields.size() != header_.size()) {
      throw Error(where(line_) + ": the row has " + std::to_string(row.fields.size()) +
                  " fields, the header has " + std::to_string(header_.size()));
    }
    return true;
  }
  return false;
}

std::string Reader::where(std::size_t line, std::size_t column) const {
  // Appended piece by piece: GCC 12 warns (-Wrestrict, a false positive) on chained operator+.
  std::string s = path_;
  s += ':';
  s += std::to_string(line);
  if (column > 0) {
    s += ':';
    s += std::to_string(column);
  }
  return s;
}

}  // namespace driftflow::csv
