#include "normalise/normalise_stage.hpp"

#include "engine/builtin.hpp"

namespace driftflow {

void NormaliseStage::fit(LaneModel& model) {
  norm_.emplace(Normaliser::fit(model.prior));
  for (double& v : model.prior) v = norm_->forward(v);
  model.put(*norm_);
  const Normaliser n = *norm_;
  model.to_input = [prev = std::move(model.to_input), n](double y) { return prev(n.inverse(y)); };
}

void NormaliseStage::process(std::span<Sample> samples, std::uint64_t) {
  for (Sample& s : samples) s.value = norm_->forward(s.value);  // NaN stays NaN
}

void builtin::register_normalise(Registry& r) {
  StageType t;
  t.name = "normalise";
  t.summary = "min-max normalisation of the prior window to [-1, 1] (paper eq. 7)";
  t.details =
      "y = 2 (x - lo) / (hi - lo) - 1 with lo, hi the minimum and maximum of the prior window as "
      "it arrives (clipped, after outlier_clip). Later samples use the same map and may leave "
      "[-1, 1]; outputs are mapped back to input units at the end of the lane. A constant prior "
      "window (a dead sensor) is an error.";
  t.make_lane = [](const ParamValues&) { return std::make_unique<NormaliseStage>(); };
  r.add(std::move(t));
}

}  // namespace driftflow
