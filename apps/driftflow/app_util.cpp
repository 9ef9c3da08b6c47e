#include "app_util.hpp"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <unistd.h>

namespace driftflow::cli {

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  tmp_ = path_ + ".tmp." + std::to_string(::getpid());
  f_ = std::fopen(tmp_.c_str(), "wb");
  if (!f_) {
    const std::string why = std::strerror(errno);
    throw std::runtime_error("cannot write " + path_ + ": " + why);
  }
}

AtomicFile::~AtomicFile() {
  if (f_) {
    std::fclose(f_);
    std::remove(tmp_.c_str());
  }
}

void AtomicFile::fail(const std::string& what) {
  const std::string why = std::strerror(errno);
  std::fclose(f_);
  f_ = nullptr;
  std::remove(tmp_.c_str());
  throw std::runtime_error(what + " " + path_ + ": " + why);
}

void AtomicFile::write(const std::string& text) {
  if (std::fwrite(text.data(), 1, text.size(), f_) != text.size()) fail("cannot write");
}

void AtomicFile::commit() {
  if (std::fflush(f_) != 0 || std::ferror(f_)) fail("cannot write");
  if (std::fclose(f_) != 0) {
    f_ = nullptr;
    const std::string why = std::strerror(errno);
    std::remove(tmp_.c_str());
    throw std::runtime_error("cannot write " + path_ + ": " + why);
  }
  f_ = nullptr;
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp_.c_str());
    throw std::runtime_error("cannot rename the finished output to " + path_ + ": " + why);
  }
}

void make_parent_dirs(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (parent.empty()) return;
  std::error_code ec;
  std::filesystem::create_directories(parent, ec);
  if (ec) {
    throw std::runtime_error("cannot create the folder " + parent.string() + ": " + ec.message());
  }
}

bool is_terminal(std::FILE* f) {
  return ::isatty(::fileno(f)) == 1;
}

std::string Table::str() const {
  std::vector<std::size_t> w(header_.size(), 0);
  auto widen = [&](const std::vector<std::string>& r) {
    for (std::size_t i = 0; i < r.size() && i < w.size(); ++i) w[i] = std::max(w[i], r[i].size());
  };
  widen(header_);
  for (const auto& r : rows_) widen(r);
  auto line = [&](const std::vector<std::string>& r) {
    std::string s;
    for (std::size_t i = 0; i < w.size(); ++i) {
      const std::string& c = i < r.size() ? r[i] : std::string();
      const std::string pad(w[i] - c.size(), ' ');
      if (i) s += "  ";
      s += i == 0 ? c + pad : pad + c;
    }
    while (!s.empty() && s.back() == ' ') s.pop_back();
    return s + "\n";
  };
  std::string out = line(header_);
  for (const auto& r : rows_) out += line(r);
  return out;
}

std::string fmt(double v, int digits) {
  if (!std::isfinite(v)) return "-";
  char b[48];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}

Progress::Progress(std::string label, std::uint64_t total, bool enabled)
    : label_(std::move(label)), total_(total), enabled_(enabled && is_terminal(stderr)) {
  if (enabled_) thread_ = std::thread([this] { run(); });
}

Progress::~Progress() {
  finish();
}

void Progress::finish() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
  std::fprintf(stderr, "\r\033[K");
  std::fflush(stderr);
}

void Progress::run() {
  const auto start = std::chrono::steady_clock::now();
  std::unique_lock<std::mutex> lock(mu_);
  while (!cv_.wait_for(lock, std::chrono::milliseconds(200), [this] { return stop_; })) {
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double done = static_cast<double>(done_.load(std::memory_order_relaxed));
    const double rate = secs > 0 ? done / secs : 0;
    const double total = static_cast<double>(total_);
    std::string left = "-";
    if (rate > 0 && total > done) left = fmt((total - done) / rate, 2) + " s";
    std::fprintf(stderr, "\r\033[K%s: %3.0f%%  %s of %s samples, %s samples/s, %s left",
                 label_.c_str(), total > 0 ? 100.0 * done / total : 0.0, fmt(done, 3).c_str(),
                 fmt(total, 3).c_str(), fmt(rate, 3).c_str(), left.c_str());
    std::fflush(stderr);
  }
}

}  // namespace driftflow::cli
