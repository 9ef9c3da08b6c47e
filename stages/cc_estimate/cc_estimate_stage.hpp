// The C-C estimate as a lane stage. Internal to the library.
#pragma once

#include <driftflow/cc_estimate.hpp>
#include <driftflow/stage.hpp>

namespace driftflow {

// fit: tau, tau_w and m of the (clipped, normalised) prior window, attached as a CcResult and a
// PhaseSpace. process: nothing; the estimate concerns the prior window only.
class CcEstimateStage final : public LaneStage {
 public:
  explicit CcEstimateStage(const CcOptions& o) : options_(o) {}
  void fit(LaneModel& model) override;
  void process(std::span<Sample>, std::uint64_t) override {}

 private:
  CcOptions options_;
};

}  // namespace driftflow
