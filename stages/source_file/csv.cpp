#include "source_file/csv.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fcntl.h>
#include <fstream>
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

void append_number(std::string& out, double v, int digits) {
  if (std::isnan(v)) {
    out += "nan";
    return;
  }
  char buf[48];
  const auto [end, ec] =
      std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, digits);
  out.append(buf, end);
}

std::string quote(std::string_view field, char delimiter) {
  // Spaces and tabs at either end are trimmed from an unquoted field when it is read back.
  const auto blank = [](char c) { return c == ' ' || c == '\t'; };
  const bool needs = field.find_first_of("\"\r\n") != std::string_view::npos ||
                     field.find(delimiter) != std::string_view::npos ||
                     (!field.empty() && (blank(field.front()) || blank(field.back())));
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
  // Without waiting for a writer (a FIFO's open would block until one comes, where no stop is
  // seen); reads wait in short steps below instead, so the descriptor blocks again after this.
  fd_ = ::open(path_.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd_ < 0) throw IoError("cannot open " + path_ + ": " + std::strerror(errno));
  ::fcntl(fd_, F_SETFL, ::fcntl(fd_, F_GETFL) & ~O_NONBLOCK);
  struct stat st {};
  regular_ = ::fstat(fd_, &st) == 0 && S_ISREG(st.st_mode);
  if (regular_) ::posix_fadvise(fd_, 0, 0, POSIX_FADV_SEQUENTIAL);
  buf_.resize(1 << 16);
  max_line_ = options_.max_line_bytes;
  // A constructor that throws runs no destructor: the descriptor is closed here, or every
  // refused file would leak one (found by fuzzing: after about a thousand, nothing opens).
  try {
    read_header();
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

void Reader::read_header() {
  Row row;
  bool found = false;
  in_header_ = true;
  while (read_line(row.text)) {
    ++line_;
    if (overlong_ > 0) {
      throw Error(where(line_) + ": the header line is " + std::to_string(overlong_) +
                  " bytes long, more than " + std::to_string(max_line_) +
                  ": this does not look like a CSV file");
    }
    if (line_ == 1 && row.text.rfind("\xEF\xBB\xBF", 0) == 0) row.text.erase(0, 3);  // a BOM
    if (!skippable(row.text)) {
      found = true;
      break;
    }
  }
  in_header_ = false;
  if (!found && options_.stop && options_.stop->load()) throw Interrupted();
  if (!found) {
    throw Error(path_ + (line_ == 0 ? ": the file is empty (no header line)"
                                    : ": no header line, only blank or comment lines"));
  }
  // Text has no control bytes but tabs: a header with one is a binary file, whose "column
  // names" would only garble the messages that list them.
  for (std::size_t i = 0; i < row.text.size(); ++i) {
    const auto c = static_cast<unsigned char>(row.text[i]);
    if ((c < 0x20 && c != '\t') || c == 0x7F) {
      static const char* hex = "0123456789abcdef";
      throw Error(where(line_, i + 1) + ": the header holds the byte 0x" + hex[c >> 4] +
                  hex[c & 15] + ", which text does not: this does not look like a CSV file");
    }
  }
  // A data row may well be longer than its header (numbers are wider than names), but not by
  // much more than this.
  max_line_ = std::max(max_line_, 16 * row.text.size());
  std::string error;
  if (!split(row, error, options_.delimiter)) throw Error(where(line_) + ": " + error);
  for (const Field& f : row.fields) header_.emplace_back(f.text);
  header_text_ = row.text;
}

Reader::~Reader() {
  if (fd_ >= 0) ::close(fd_);
}

void Reader::settle_eol() {
  // The first CR or LF read: a CR with no LF after it makes CR the line end of the file. A CR
  // last in the buffer waits for the next byte (or the end of the file).
  for (std::size_t i = begin_; i < end_; ++i) {
    if (buf_[i] == '\n') {
      eol_known_ = true;
      return;
    }
    if (buf_[i] == '\r') {
      if (i + 1 == end_ && !eof_) return;
      eol_known_ = true;
      if (i + 1 == end_ || buf_[i + 1] != '\n') eol_ = '\r';
      return;
    }
  }
}

bool Reader::read_line(std::string& text) {
  // The start of an overlong line is kept for the message that names it; the rest is let go.
  constexpr std::size_t kKeep = 256;
  overlong_ = 0;
  // Takes the line's `n` bytes at the front of the buffer (`skip` more: its newline).
  const auto take = [&](std::size_t n, std::size_t skip) {
    const char* from = buf_.data() + begin_;
    if (overlong_ == 0 && n <= max_line_) {
      text.assign(from, n);
    } else {
      if (overlong_ == 0) text.assign(from, std::min(n, kKeep));
      overlong_ += n;
    }
    begin_ += n + skip;
    bytes_.fetch_add(n + skip, std::memory_order_relaxed);
  };
  while (true) {
    const char* from = buf_.data() + begin_;
    if (!eol_known_) settle_eol();
    if (eol_known_ && eol_ == '\n') {
      if (const void* nl = std::memchr(from, '\n', end_ - begin_)) {
        take(static_cast<std::size_t>(static_cast<const char*>(nl) - from), 1);
        break;
      }
    } else if (eol_known_) {
      // A file whose lines end in CR: a CR, an LF or a CR LF ends a line (found by fuzzing: a
      // file may mix them, and no line may hold a line break). A CR last in the buffer waits
      // for the next byte.
      const char* end = buf_.data() + end_;
      const char* q = from;
      while (q < end && *q != '\r' && *q != '\n') ++q;
      if (q < end && !(*q == '\r' && q + 1 == end && !eof_)) {
        const std::size_t skip = *q == '\r' && q + 1 < end && q[1] == '\n' ? 2 : 1;
        take(static_cast<std::size_t>(q - from), skip);
        break;
      }
    }
    if (eof_) {
      eol_known_ = true;
      if (begin_ == end_ && overlong_ == 0) return false;
      take(end_ - begin_, 0);  // the last line, without its newline
      break;
    }
    if (end_ - begin_ > max_line_) {
      // Already longer than any row: keep its start and read past the rest, so that a line of
      // any length costs no more memory than the buffer. Not for the header: a header that long
      // is refused at once (/dev/zero, a binary file), so the read is bounded.
      take(end_ - begin_, 0);
      begin_ = end_ = 0;
      if (in_header_) break;
    } else if (begin_ > 0) {
      // Keep the part of a line read so far at the front; grow for a line longer than the buffer.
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
      throw IoError("reading " + path_ + " failed: " + std::strerror(errno));
    }
  }
  if (overlong_ == 0 && !text.empty() && text.back() == '\r') text.pop_back();
  return true;
}

bool Reader::ready(int timeout_ms) {
  if (regular_ || eof_) return true;
  if (std::memchr(buf_.data() + begin_, '\n', end_ - begin_) ||
      std::memchr(buf_.data() + begin_, '\r', end_ - begin_)) {
    return true;
  }
  pollfd p{fd_, POLLIN, 0};
  return ::poll(&p, 1, std::max(0, timeout_ms)) > 0;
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
  // A name the column's name starts with, or holds, is what a user most likely meant ("gz" for
  // "gz_dps"), before any name a few edits away ("t_s"): those rank first, the shortest first.
  std::string best;
  std::size_t best_d = std::numeric_limits<std::size_t>::max();
  const auto lower = [](std::string_view s) {
    std::string out(s);
    for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return out;
  };
  const std::string want = lower(name);
  for (const std::string& h : header_) {
    const std::string lh = lower(h);
    std::size_t d = edit_distance(name, h);
    if (!want.empty() && lh.rfind(want, 0) == 0) {
      d = h.size() - name.size();  // a prefix: first, the closest in length first
    } else if (!want.empty() && lh.find(want) != std::string::npos) {
      d = (std::size_t{1} << 30) + h.size();  // held inside: after the prefixes
    } else {
      d += std::size_t{1} << 31;  // no match of the text: by edit distance, after every match
    }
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
    row.overlong = overlong_;
    if (overlong_ > 0) {
      row.line = line_;
      row.fields.clear();
      if (options_.strict) throw Error(where(line_) + ": " + overlong_message(overlong_));
      return true;
    }
    if (skippable(row.text)) continue;
    row.line = line_;
    std::string error;
    row.malformed.clear();
    if (!split(row, error, options_.delimiter)) {
      if (options_.strict) throw Error(where(line_) + ": " + error);
      row.fields.clear();
      row.malformed = error;
      return true;
    }
    if (options_.strict && row.fields.size() != header_.size()) {
      throw Error(where(line_) + ": the row has " + std::to_string(row.fields.size()) +
                  " fields, the header has " + std::to_string(header_.size()));
    }
    return true;
  }
  return false;
}

std::string Reader::overlong_message(std::uint64_t bytes) const {
  return "the line is " + std::to_string(bytes) + " bytes long, longer than any row can be (" +
         std::to_string(max_line_) + " bytes)";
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

std::uint64_t count_lines(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw Error(path + ": cannot be opened");
  std::vector<char> buf(std::size_t{1} << 20);
  std::uint64_t n = 1;
  while (f) {
    f.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    n += static_cast<std::uint64_t>(std::count(buf.data(), buf.data() + f.gcount(), '\n'));
  }
  return n;
}

}  // namespace driftflow::csv
