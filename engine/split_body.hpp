// The body of a source's split node: one serial node per source marks each lane's prior
// window in a chunk (the lane's model is fitted on the batch in which its prior completes) and
// sends each lane its batch. Internal to the library.
//
// Threading: called by its serial node only. Lifetime: refers to the run state and to the
// lanes' first nodes, which outlive the graph's run.
#pragma once

#include <vector>

#include <tbb/flow_graph.h>

#include "engine/run_state.hpp"

namespace driftflow::graph {

class SplitBody {
 public:
  // `lane_inputs[L]`: where lane L's batches go (its first stage, or the writer).
  SplitBody(RunState& run, std::size_t source, const tsan::GraphMarks& marks,
            const std::vector<tbb::flow::receiver<LaneBatch>*>& lane_inputs)
      : run_(&run), source_(source), marks_(&marks), lane_inputs_(&lane_inputs) {}
  void operator()(const ChunkPtr& c) const;

 private:
  RunState* run_;
  std::size_t source_;
  const tsan::GraphMarks* marks_;
  const std::vector<tbb::flow::receiver<LaneBatch>*>* lane_inputs_;
};

}  // namespace driftflow::graph
