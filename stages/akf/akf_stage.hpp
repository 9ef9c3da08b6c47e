// The AKF-PSR update as a lane stage. Internal to the library.
#pragma once

#include <driftflow/akf_psr.hpp>
#include <driftflow/stage.hpp>

namespace driftflow {

// The akf stage's own options (the phase space comes from the neighbours stage): its
// parameters, and all of its values, where a plugin rule's parameters are found.
struct AkfStageOptions : AkfParams {
  ParamValues values = ParamValues();
};

// fit: takes the neighbour model built by the neighbours stage and sets up the filter (Q, R,
// P_0) on the prior window. process: one neighbour search, transition and Kalman update per
// sample; a missing sample advances on the prediction and stays NaN. A runaway output (the
// filter diverged, AkfPsr::update) is an error naming the sample, not a NaN written on.
class AkfStage final : public LaneStage {
 public:
  explicit AkfStage(const AkfStageOptions& o) : options_(o) {}
  void fit(LaneModel& model) override;
  void process(std::span<Sample> samples, std::uint64_t first) override;

 private:
  AkfStageOptions options_;
  std::optional<AkfPsr> akf_;
};

}  // namespace driftflow
