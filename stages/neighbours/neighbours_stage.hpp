// The phase space and its neighbour index as a lane stage. Internal to the library.
#pragma once

#include <driftflow/neighbour_model.hpp>
#include <driftflow/stage.hpp>

namespace driftflow {

struct NeighboursOptions {
  int tau = 0;    // 0: from cc_estimate
  int m = 0;      // 0: from cc_estimate (or from tau_w and the given tau)
  int n_max = 0;  // 0: the prior window's length
  int l = 0;      // 0: 2m + 2
  int theiler = 0;
  NeighbourSearch search = NeighbourSearch::automatic;
};

// fit: settles tau, m, n_max and l (attached as a PhaseSpace), builds the phase-space store and
// its KD-tree index over the prior window, and attaches it (an AnyNeighbourModel) for akf to
// take. process: nothing here. The search of each step needs the output of the step before (the
// store holds compensated values), so the per-sample search runs inside the akf stage, on the
// model this stage built.
class NeighboursStage final : public LaneStage {
 public:
  explicit NeighboursStage(const NeighboursOptions& o) : options_(o) {}
  void fit(LaneModel& model) override;
  void process(std::span<Sample>, std::uint64_t) override {}

 private:
  NeighboursOptions options_;
};

}  // namespace driftflow
