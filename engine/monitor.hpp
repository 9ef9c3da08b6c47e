// The monitor of a run: a thread beside the graph that passes the caller's stop flag on to the
// run's (RunState::stop, and RunState::interrupted) and reports progress about five times a
// second. Internal to the library.
//
// Threading: its own thread, from construction to destruction; it reads the run's atomics and
// the sources' progress(), and calls the caller's progress callback from that thread.
// Lifetime: the run state outlives it.
#pragma once

#include <condition_variable>
#include <mutex>
#include <thread>

#include "engine/run_state.hpp"

namespace driftflow::graph {

class Monitor {
 public:
  explicit Monitor(RunState& run);
  ~Monitor();  // ends the thread
  Monitor(const Monitor&) = delete;
  Monitor& operator=(const Monitor&) = delete;

 private:
  void watch();
  RunProgress progress() const;

  RunState& run_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool done_ = false;
  std::thread thread_;
};

}  // namespace driftflow::graph
