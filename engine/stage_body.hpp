// The body of a lane's stage node: one serial node per lane and stage runs that stage on the
// lane's samples of each chunk, in place, and times it. Internal to the library.
//
// A failure is the lane's: it is reported once (lane, stage and sample), the lane's later
// batches pass on unprocessed and marked failed, and the other lanes go on.
//
// Threading: called by its serial node only; different lanes' bodies run in parallel and
// share only the run's Failure. Lifetime: refers to the run state, which outlives the graph.
#pragma once

#include "engine/run_state.hpp"

namespace driftflow::graph {

class StageBody {
 public:
  StageBody(RunState& run, LaneState& lane, std::size_t stage, const tsan::GraphMarks& marks)
      : run_(&run), lane_(&lane), stage_(stage), marks_(&marks) {}
  LaneBatch operator()(LaneBatch b) const;

 private:
  RunState* run_;
  LaneState* lane_;
  std::size_t stage_;
  const tsan::GraphMarks* marks_;
};

}  // namespace driftflow::graph
