// How a source's chunks enter the graph, and what bounds them: at most `in_flight` chunks per
// source exist at a time, whatever the input's length. Internal to the library.
//
//   a file: an input_node that reads a chunk per call -> a limiter_node of in_flight
//   a live device: a thread of its own that blocks on the device, bounded by a semaphore of
//     in_flight slots
//
// Both hand chunks to the source's split (through its sequencer); the writer gives a slot
// back (give_back()) when a chunk has left the graph. A device's blocking reads run outside
// the graph's workers, so a quiet port holds no worker; its thread holds the graph's wait
// count (reserve_wait / release_wait, as an async_node's gateway does), so wait_for_all()
// waits for it. Not an async_node: its gateway's try_put drops what a full limiter refuses,
// while a device must wait for room.
//
// Threading: the reader's state (chunk number, rows read) is touched by the input node's body
// or by the device thread only, and read after the graph. Lifetime: the graph and the run
// state outlive it; join() before either ends.
#pragma once

#include <cstdint>
#include <memory>
#include <semaphore>
#include <thread>

#include <tbb/flow_graph.h>

#include "engine/run_state.hpp"

namespace driftflow::graph {

class SourceFeed {
 public:
  SourceFeed(tbb::flow::graph& g, RunState& run, std::size_t source,
             tbb::flow::receiver<ChunkPtr>& split, const tsan::GraphMarks& marks);
  SourceFeed(const SourceFeed&) = delete;
  SourceFeed& operator=(const SourceFeed&) = delete;
  ~SourceFeed() { join(); }

  void start();      // after the graph's setup
  void give_back();  // a chunk of this source has left the graph
  void join();       // the device thread, once the graph has ended
  std::uint64_t rows() const { return rows_; }

 private:
  ChunkPtr read();  // the next chunk, or null at the end, on a stop or a failure
  void feed_device();

  tbb::flow::graph& g_;
  RunState& run_;
  std::size_t source_;
  tbb::flow::receiver<ChunkPtr>& split_;
  const tsan::GraphMarks& marks_;
  std::uint64_t seq_ = 0, rows_ = 0;
  // A file:
  std::unique_ptr<tbb::flow::input_node<ChunkPtr>> input_;
  std::unique_ptr<tbb::flow::limiter_node<ChunkPtr>> limiter_;
  // A device:
  std::unique_ptr<std::counting_semaphore<1024>> slots_;
  std::thread device_;
};

}  // namespace driftflow::graph
