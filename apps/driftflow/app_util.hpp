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

#include <driftflow/pipeline.hpp>

#include "engine/table.hpp"

namespace driftflow::cli {

bool is_terminal(std::FILE* f);

// One column of a CSV file read through the file source, so that a bad cell is an error naming
// file, line and column as in a pipeline: the values divided by `scale`, at most `max_rows` (0 =
// all), and the sample period from the time column (`time`: a name, "" for t_s when the file has
// it, "none"); the period is NaN when there is no time column. `prior`: the prior window's
// length, after which a value beyond the source's max_excursion of it is an error naming its
// line, as in a pipeline (0: none).
struct ColumnValues {
  std::vector<double> values;
  double period = 0;
  std::string no_period;  // with a NaN period: why, as no_rate() says it
};

// "FILE: no sample rate: it has no time column" or "... its time stamps give none (N out of
// order or unreadable, the first at line L)", for a source whose period is NaN.
std::string no_rate(const std::string& file, const SourceFaults& faults);
// "2 out of order, 1 jump (lines 3, 4, 900)": the faults of a source's time stamps, for a
// warning; empty when there are none.
std::string time_faults(const SourceFaults& faults);
ColumnValues read_column(const std::string& file, const std::string& column, double scale,
                         std::uint64_t max_rows, const std::string& time, std::uint64_t prior = 0);

// "a, b,c" as {"a", "b", "c"}: a flag's comma-separated list, spaces around items dropped,
// empty items left out.
std::vector<std::string> split_list(const std::string& s);

// The warnings of each lane's stages (a C-C estimate clamped, a t_max lowered), one line each
// on stderr: "driftflow: warning: lane mpu0.gx: cc_estimate: ...".
void print_lane_warnings(const RunSummary& r);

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
