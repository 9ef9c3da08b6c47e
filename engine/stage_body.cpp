#include "engine/stage_body.hpp"

namespace driftflow::graph {

LaneBatch StageBody::operator()(LaneBatch b) const {
  LaneState& lane = *lane_;
  StageRunner& runner = lane.runners[stage_];
  const tsan::BodyScope body(*marks_, &runner);
  const tsan::Held lane_data(&b.chunk->lanes[b.k]);
  if (b.failed || lane.failed->load()) {
    b.failed = true;
    return b;
  }
  Failure& failure = run_->failure;
  const auto t0 = Clock::now();
  try {
    runner.run(b.chunk->lanes[b.k], b.chunk->first_row, b.model.get());
  } catch (const Interrupted&) {
    b.failed = true;  // the run was asked to stop: not a failure of the lane
  } catch (const Error& e) {
    failure.set(lane_message(lane, *b.chunk, e), true, error_kind(e), e.sample());
    b.failed = true;
  } catch (const std::exception& e) {
    failure.set(lane.where + ": lane " + lane.info.name + ": stage " + runner.name() + ": " +
                    e.what() + in_chunk(*b.chunk),
                false, error_kind(e));
    b.failed = true;
  } catch (...) {
    failure.set(lane.where + ": lane " + lane.info.name + ": stage " + runner.name() +
                    ": threw something that is not a std::exception" + in_chunk(*b.chunk),
                false, ErrorKind::internal);
    b.failed = true;
  }
  if (b.failed) lane.failed->store(true);
  lane.seconds[stage_] += std::chrono::duration<double>(Clock::now() - t0).count();
  return b;
}

}  // namespace driftflow::graph
