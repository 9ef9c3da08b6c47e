#include "app_util.hpp"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <unistd.h>

#include <driftflow/pipeline.hpp>
#include <driftflow/registry.hpp>

#include "source_file/file_source.hpp"

namespace driftflow::cli {

bool is_terminal(std::FILE* f) {
  return ::isatty(::fileno(f)) == 1;
}

ColumnValues read_column(const std::string& file, const std::string& column, double scale,
                         std::uint64_t max_rows, const std::string& time, std::uint64_t prior) {
  StageConfig src;
  src.type = builtin_stages().find(StageKind::source, "file");
  src.values = ParamValues(src.type->params);
  src.values.set(file_params::path, file);
  src.values.set(file_params::columns, std::vector<std::string>{column});
  if (!time.empty()) src.values.set(file_params::time, time);
  src.values.set(file_params::scale, scale);
  if (max_rows > 0) src.values.set(file_params::max_rows, static_cast<double>(max_rows));
  src.values.set(file_params::bad_rows,
                 static_cast<double>(choice_index(file_params::bad_rows, "fail")));
  SourceContext ctx;
  ctx.n_min = prior > 0 ? prior : max_rows;
  ctx.chunk_rows = 65536;
  ctx.chunk_samples = 65536;
  ctx.bad_row_note = " (every row read must hold a number)";
  const std::unique_ptr<Source> source = src.type->make_source(src.values, ctx);
  ColumnValues out;
  out.period = std::numeric_limits<double>::quiet_NaN();
  for (Chunk c; source->next(c); c = Chunk{}) {
    for (const Sample& s : c.lanes[0]) out.values.push_back(s.value);
    if (std::isfinite(c.period)) out.period = c.period;
  }
  if (!std::isfinite(out.period)) out.no_period = no_rate(file, source->faults());
  return out;
}

std::string no_rate(const std::string& file, const SourceFaults& f) {
  const std::uint64_t faults = f.time_backwards + f.time_unreadable;
  if (faults == 0 || f.first_time_faults.empty())
    return file + ": no sample rate: it has no time column";
  return file + ": no sample rate: its time stamps give none (" + std::to_string(faults) +
         " out of order or unreadable, the first at line " +
         std::to_string(f.first_time_faults.front()) + ")";
}

std::string time_faults(const SourceFaults& f) {
  std::string out;
  const auto add = [&](std::uint64_t n, const char* one, const char* many) {
    if (n == 0) return;
    if (!out.empty()) out += ", ";
    out += std::to_string(n);
    out += n == 1 ? one : many;
  };
  add(f.time_backwards, " out of order", " out of order");
  add(f.time_unreadable, " unreadable", " unreadable");
  add(f.time_jumps, " jump", " jumps");
  if (out.empty() || f.first_time_faults.empty()) return out;
  out += f.first_time_faults.size() == 1 ? " (line " : " (lines ";
  for (std::size_t i = 0; i < f.first_time_faults.size(); ++i) {
    if (i) out += ", ";
    out += std::to_string(f.first_time_faults[i]);
  }
  const std::uint64_t all = f.time_backwards + f.time_unreadable + f.time_jumps;
  out += all > f.first_time_faults.size() ? ", ...)" : ")";
  return out;
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    while (!item.empty() && item.front() == ' ') item.erase(0, 1);
    while (!item.empty() && item.back() == ' ') item.pop_back();
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

void print_lane_warnings(const RunSummary& r) {
  for (std::size_t L = 0; L < r.models.size(); ++L) {
    if (!r.models[L]) continue;
    for (const std::string& w : r.models[L]->warnings) {
      std::fprintf(stderr, "driftflow: warning: lane %s: %s\n", r.lanes[L].c_str(), w.c_str());
    }
  }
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
