// Running a pipeline as one oneTBB flow graph.
//
//   file source:   input_node -> limiter_node (in_flight chunks) -> [seq] split
//   device source: a thread of its own, bounded by a semaphore    -> [seq] split
//   split (serial, per source): marks each lane's prior window, sends each lane its batch
//   lane: [seq] stage 1 -> [seq] stage 2 -> ... (serial function_nodes)
//   write (serial, one for the run): collects the lanes of each chunk, hands complete chunks to
//          the sinks in order per source, then releases the source's limiter or semaphore
//
// [seq] is a sequencer_node that lets chunks through in the order of their number. It is needed:
// a serial function_node hands its next queued message to another worker *before* it passes on
// the output of the current one (oneTBB's function_input::apply_body_impl_bypass), so two nodes
// in a chain can see messages in different orders, and a filter fed chunk 8 before chunk 7
// computes something else. The writer puts the lanes of a chunk back together by number too.
//
// The graph's queues are unbounded, but nothing enters the graph unless the limiter lets it, so
// at most in_flight chunks per source exist at a time, whatever the input's length.
//
// Each node's body is a named class in its own file: SourceFeed (source_feed.hpp), SplitBody,
// StageBody, ChunkWriter; what they share is the RunState (run_state.hpp), made before the
// graph; the Monitor passes the caller's stop flag on and reports progress.
#include <optional>

#include <tbb/flow_graph.h>
#include <tbb/task_arena.h>

#include <driftflow/pipeline.hpp>

#include "engine/chunk_writer.hpp"
#include "engine/monitor.hpp"
#include "engine/run_state.hpp"
#include "engine/source_feed.hpp"
#include "engine/split_body.hpp"
#include "engine/stage_body.hpp"

namespace driftflow {

namespace {

namespace flow = tbb::flow;
using graph::ChunkPtr;
using graph::LaneBatch;

// The graph of one run, wired over its state; run() runs it to the end.
class RunGraph {
 public:
  explicit RunGraph(graph::RunState& run)
      : run_(run),
        writer_body_(run, marks_, [this](std::size_t s) { feeds_[s]->give_back(); }),
        writer_(g_, flow::serial, [this](const LaneBatch& b) { writer_body_(b); }) {
    lane_inputs_.resize(run.lanes.size(), &writer_);
    for (std::size_t L = 0; L < run.lanes.size(); ++L) wire_lane(L);
    for (std::size_t s = 0; s < run.sources.size(); ++s) {
      split_order_.push_back(std::make_unique<ChunkOrder>(g_, &chunk_seq));
      splits_.push_back(std::make_unique<SplitNode>(
          g_, flow::serial, graph::SplitBody(run, s, marks_, lane_inputs_)));
      flow::make_edge(*split_order_[s], *splits_[s]);
      feeds_.push_back(std::make_unique<graph::SourceFeed>(g_, run, s, *split_order_[s], marks_));
    }
  }

  void run() {
    tsan::release(&marks_.setup);
    for (auto& feed : feeds_) feed->start();
    g_.wait_for_all();
    for (auto& feed : feeds_) feed->join();
    g_.wait_for_all();
    tsan::acquire(&marks_.done);
    for (auto& feed : feeds_) run_.summary.rows_read.push_back(feed->rows());
  }

 private:
  using StageNode = flow::function_node<LaneBatch, LaneBatch>;
  using LaneOrder = flow::sequencer_node<LaneBatch>;
  using SplitNode = flow::function_node<ChunkPtr, flow::continue_msg>;
  using ChunkOrder = flow::sequencer_node<ChunkPtr>;
  static std::size_t batch_seq(const LaneBatch& b) { return b.chunk->seq; }
  static std::size_t chunk_seq(const ChunkPtr& c) { return c->seq; }

  // A lane: [seq] stage 1 -> [seq] stage 2 -> ... -> the writer.
  void wire_lane(std::size_t L) {
    graph::LaneState& lane = run_.lanes[L];
    auto& order = lane_order_.emplace_back();
    auto& nodes = lane_nodes_.emplace_back();
    for (std::size_t i = 0; i < lane.runners.size(); ++i) {
      order.push_back(std::make_unique<LaneOrder>(g_, &batch_seq));
      nodes.push_back(
          std::make_unique<StageNode>(g_, flow::serial, graph::StageBody(run_, lane, i, marks_)));
      flow::make_edge(*order[i], *nodes[i]);
      if (i > 0) flow::make_edge(*nodes[i - 1], *order[i]);
    }
    if (!nodes.empty()) {
      flow::make_edge(*nodes.back(), writer_);
      lane_inputs_[L] = order.front().get();
    }
  }

  graph::RunState& run_;
  flow::graph g_;  // before the nodes, which it outlives
  const tsan::GraphMarks marks_;
  graph::ChunkWriter writer_body_;
  flow::function_node<LaneBatch, flow::continue_msg> writer_;
  std::vector<flow::receiver<LaneBatch>*> lane_inputs_;  // per lane: its first node
  std::vector<std::vector<std::unique_ptr<LaneOrder>>> lane_order_;
  std::vector<std::vector<std::unique_ptr<StageNode>>> lane_nodes_;
  std::vector<std::unique_ptr<ChunkOrder>> split_order_;
  std::vector<std::unique_ptr<SplitNode>> splits_;
  std::vector<std::unique_ptr<graph::SourceFeed>> feeds_;
};

// Runs `f` in an arena of `threads` (0: oneTBB's default).
template <class F>
void in_arena(int threads, F&& f) {
  std::optional<tbb::task_arena> arena;
  if (threads > 0) {
    arena.emplace(threads);
  } else {
    // The default arena is automatic. Not emplace(task_arena::automatic): emplace binds a
    // reference to that static member, which oneTBB declares but never defines, so the link
    // fails whenever the compiler keeps the reference (it did under the sanitizers).
    arena.emplace();
  }
  arena->execute(std::forward<F>(f));
}

}  // namespace

RunSummary run_pipeline(const PipelineSpec& spec, const RunOptions& options) {
  graph::RunState run(spec, options);  // everything before the graph: errors there cost nothing
  {
    const graph::Monitor monitor(run);
    in_arena(options.threads, [&] { RunGraph(run).run(); });
  }
  return run.finish();
}

}  // namespace driftflow
