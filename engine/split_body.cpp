#include "engine/split_body.hpp"

namespace driftflow::graph {

void SplitBody::operator()(const ChunkPtr& c) const {
  const auto& lanes_here = run_->info.lanes_of_source[source_];
  const tsan::BodyScope body(*marks_, &lanes_here);
  tsan::acquire(c.get());  // from the source that read it
  for (const std::size_t L : lanes_here) {
    LaneState& lane = run_->lanes[L];
    LaneBatch b(LaneBatchData{c, L, lane.info.index, nullptr, false});
    if (lane.failed->load()) {
      b.failed = true;
    } else {
      try {
        b.model = lane.prior->mark(c->lanes[b.k], c->first_row);
        // A long fit stops for the user's signal only: a failure elsewhere (a bad row read
        // after this chunk, another lane) stops the reading, and the rows already read are
        // still computed and written.
        if (b.model) b.model->stop = run_->options.stop;
      } catch (const Error& e) {
        run_->failure.set(lane_message(lane, *c, e), true, error_kind(e), e.sample());
        b.failed = true;
        lane.failed->store(true);
      }
    }
    tsan::release(&c->lanes[b.k]);
    (*lane_inputs_)[L]->try_put(b);
  }
}

}  // namespace driftflow::graph
