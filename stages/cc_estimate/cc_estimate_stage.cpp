#include "cc_estimate/cc_estimate_stage.hpp"

#include <algorithm>

#include <driftflow/error.hpp>
#include <driftflow/phase_space.hpp>

#include "engine/builtin.hpp"
#include "engine/table.hpp"

namespace driftflow {

void CcEstimateStage::fit(LaneModel& model) {
  CcOptions o = options_;
  o.cancel = model.stop;
  if (o.t_max == 0) {
    // t_max not given: the default, or as much as the prior window allows (each subseries
    // needs kMinSubseriesPoints points), said in the report.
    const int fits = static_cast<int>(model.prior.size() / CcEstimate::kMinSubseriesPoints);
    o.t_max = std::max(2, std::min(static_cast<int>(cc_params::t_max.default_value), fits));
    if (o.t_max < cc_params::t_max.default_value) {
      model.warnings.push_back(
          "cc_estimate: t_max " + std::to_string(o.t_max) + " derived from the prior window of " +
          std::to_string(model.prior.size()) + " samples (the default " +
          fmt(cc_params::t_max.default_value, 6) + " would leave " +
          std::to_string(model.prior.size() /
                         static_cast<std::size_t>(cc_params::t_max.default_value)) +
          " points per subseries, " + std::to_string(CcEstimate::kMinSubseriesPoints) +
          " are needed)");
    }
  }
  model.figures["t_max"] = o.t_max;
  CcResult r = CcEstimate(o)(model.prior);
  model.put(PhaseSpace{.tau = r.tau, .m = r.m, .l = 0});
  model.figures["tau_w"] = r.tau_w;
  model.figures["m_unclamped"] = r.m_unclamped;
  for (const std::string& w : r.warnings) model.warnings.push_back("cc_estimate: " + w);
  model.put(std::move(r));
}

void builtin::register_cc_estimate(Registry& r) {
  StageType t;
  t.name = "cc_estimate";
  t.summary = "C-C estimate of the lag tau and the dimension m on the prior window (eqs. 8-17)";
  t.details =
      "Computes S_bar, dS_bar and S_cor for t = 1..t_max on the prior window (which should be "
      "clipped and normalised before), then tau (first local minimum of dS_bar, or first zero "
      "of S_bar), tau_w (global minimum of S_cor) and m = round(tau_w / tau) + 1 clamped to "
      "[2, m_max]. Each subseries needs at least 7 points: the prior must be at least "
      "7 t_max samples; without t_max, the default 200 is lowered to what the prior allows "
      "and the report says so.";
  t.params.assign(std::begin(cc_params::all), std::end(cc_params::all));
  t.check = [](const ParamValues& v, const StageCheck& c) {
    // Only a t_max that was given can be wrong; without one it is derived from the prior.
    if (!v.given(cc_params::t_max)) return;
    const int t_max = v.integer(cc_params::t_max);
    const auto need = static_cast<std::uint64_t>(CcEstimate::kMinSubseriesPoints);
    if (c.n_min / static_cast<std::uint64_t>(t_max) < need) {
      throw Error("t_max = " + std::to_string(t_max) + " leaves " +
                  std::to_string(c.n_min / static_cast<std::uint64_t>(t_max)) +
                  " points per subseries for a prior of " + std::to_string(c.n_min) +
                  "; at least " + std::to_string(need) +
                  " are needed: t_max <= " + std::to_string(c.n_min / need) + " would fit");
    }
  };
  t.make_lane = [](const ParamValues& v) {
    CcOptions o;
    o.t_max = v.given(cc_params::t_max) ? v.integer(cc_params::t_max) : 0;  // 0: derive in fit
    o.tau_rule = v.choice_as<TauRule>(cc_params::tau_rule);
    o.m_rule = v.choice_as<MRule>(cc_params::m_rule);
    o.m_max = v.integer(cc_params::m_max);
    return std::make_unique<CcEstimateStage>(o);
  };
  r.add(std::move(t));
}

}  // namespace driftflow
