// Helpers of the command-line tool: files written under their final name only when complete,
// text tables, and a progress line on terminals.
//
// Threading: AtomicFile and Table belong to one thread. Progress runs its own printing thread
// and may be advanced from any number of threads. Lifetime: plain RAII objects.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace driftflow::cli {

// Writes to a temporary file beside `path` and renames it to `path` on commit(), so no
// half-written file is ever left under the final name. Destroyed without commit(), it removes
// the temporary. Throws std::runtime_error naming the file when it cannot be created, written
// or renamed (a full disk, a missing or unwritable folder): a failure of the environment, not of
// the input, so the tool exits with status 1 for it.
class AtomicFile {
 public:
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void write(const std::string& text);
  void commit();
  const std::string& path() const { return path_; }

 private:
  void fail(const std::string& what);
  std::string path_, tmp_;
  std::FILE* f_ = nullptr;
};

// Creates the parent folders of a file path when missing; throws std::runtime_error.
void make_parent_dirs(const std::string& path);

bool is_terminal(std::FILE* f);

// Columns of text, the first left-aligned and the rest right-aligned.
class Table {
 public:
  explicit Table(std::vector<std::string> header) : header_(std::move(header)) {}
  void add(std::vector<std::string> row) { rows_.push_back(std::move(row)); }
  std::string str() const;

 private:
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;
};

// A number with `digits` significant digits, or "-" when it is not finite.
std::string fmt(double v, int digits = 4);

// "label: 42% 1.2 M of 2.9 M samples, 3.1 M samples/s, 1 s left" on stderr, every 0.2 s,
// when stderr is a terminal and `enabled`; nothing otherwise. The line is cleared at the end.
class Progress {
 public:
  Progress(std::string label, std::uint64_t total, bool enabled);
  ~Progress();
  void add(std::uint64_t n) { done_.fetch_add(n, std::memory_order_relaxed); }
  void finish();

 private:
  void run();
  std::string label_;
  std::uint64_t total_;
  std::atomic<std::uint64_t> done_{0};
  bool enabled_;
  bool stop_ = false;
  std::mutex mu_;
  std::condition_variable cv_;
  std::thread thread_;
};

}  // namespace driftflow::cli
