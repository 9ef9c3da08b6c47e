#include "ar1_kf/ar1_kf_stage.hpp"

#include <limits>

#include "engine/builtin.hpp"

namespace driftflow {

void Ar1KfStage::fit(LaneModel& model) {
  kf_.emplace(Ar1Kalman::from_prior(model.prior));
  model.lend(*kf_);
  model.figures["ar1_phi"] = kf_->fit().phi;
  model.figures["q"] = kf_->q();
  model.figures["r"] = kf_->r();
}

void Ar1KfStage::process(std::span<Sample> samples, std::uint64_t) {
  for (Sample& s : samples) {
    if (s.flags & Sample::missing) {
      kf_->predict_only();
      s.value = std::numeric_limits<double>::quiet_NaN();
    } else {
      s.value = kf_->update(s.value);
    }
  }
}

void builtin::register_ar1_kf(Registry& r) {
  StageType t;
  t.name = "ar1_kf";
  t.summary = "the paper's baseline: a Kalman filter on an AR(1) model (eqs. 28-31)";
  t.details =
      "Fits phi and the residual variance w of an AR(1) model on the prior window by least "
      "squares, then filters with q = w, r = the prior variance, x_0 = 0, p_0 = r. Put it alone "
      "in `stages` to reproduce the paper's baseline (fitted on the raw prior).";
  t.make_lane = [](const ParamValues&) { return std::make_unique<Ar1KfStage>(); };
  r.add(std::move(t));
}

}  // namespace driftflow
