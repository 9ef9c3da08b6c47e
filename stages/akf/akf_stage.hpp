// The AKF-PSR update as a lane stage. Internal to the library.
#pragma once

#include <driftflow/akf_psr.hpp>
#include <driftflow/stage.hpp>

namespace driftflow {

// The akf stage's own options (the phase space comes from the neighbours stage).
struct AkfStageOptions {
  Transition transition = choice_default<Transition>(akf_params::transition);
  RuleName adaptive{std::string(akf_params::adaptive.default_string)};
  double q = -1, r = -1, p0 = -1;  // negative: the defaults of spec section 5
  double ridge = param_default<double>(akf_params::ridge);
  double b = param_default<double>(akf_params::b);
  double r_bound = param_default<double>(akf_params::r_bound);
  double motion_gate = param_default<double>(akf_params::motion_gate);
  int rest_hold = param_default<int>(akf_params::rest_hold);
  double min_rate = 0;  // lane units; 0: half the prior's long-run std
  ParamValues values =
      ParamValues();  // all of the stage's values, a plugin rule's parameters among them
};

// fit: takes the neighbour model built by the neighbours stage and sets up the filter (Q, R,
// P_0) on the prior window. process: one neighbour search, transition and Kalman update per
// sample; a missing sample advances on the prediction and stays NaN.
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
