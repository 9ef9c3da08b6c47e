#include "engine/monitor.hpp"

#include <cmath>

namespace driftflow::graph {

Monitor::Monitor(RunState& run) : run_(run), thread_([this] { watch(); }) {}

Monitor::~Monitor() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    done_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void Monitor::watch() {
  const RunOptions& options = run_.options;
  std::unique_lock<std::mutex> lock(mu_);
  auto last = Clock::now();
  while (!cv_.wait_for(lock, std::chrono::milliseconds(50), [this] { return done_; })) {
    if (options.stop && options.stop->load() && !run_.stop.load()) {
      run_.interrupted = true;
      run_.stop.store(true);
    }
    if (options.progress_callback && Clock::now() - last >= std::chrono::milliseconds(200)) {
      last = Clock::now();
      options.progress_callback(progress());
    }
  }
}

RunProgress Monitor::progress() const {
  RunProgress p;
  p.samples = run_.samples_written.load();
  p.lanes = run_.lanes.size();
  double sum = 0;
  bool known = true;
  for (const auto& src : run_.sources) {
    const double f = src->progress();
    known = known && std::isfinite(f);
    sum += f;
  }
  if (known && !run_.sources.empty()) p.fraction = sum / static_cast<double>(run_.sources.size());
  p.seconds = std::chrono::duration<double>(Clock::now() - run_.start).count();
  return p;
}

}  // namespace driftflow::graph
