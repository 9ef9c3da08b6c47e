#include "outlier_clip/outlier_clip_stage.hpp"

#include "engine/builtin.hpp"

namespace driftflow {

void OutlierClipStage::fit(LaneModel& model) {
  clip_.emplace(OutlierClip::fit(model.prior, options_));
  model.figures["clipped"] = static_cast<double>(clip_->clamp_prior(model.prior));
  model.put(*clip_);
}

void OutlierClipStage::process(std::span<Sample> samples, std::uint64_t) {
  if (clip_->apply_to() != ClipApply::stream) return;
  for (Sample& s : samples) {
    if (!(s.flags & Sample::missing)) s.value = clip_->clamp(s.value);
  }
}

void builtin::register_outlier_clip(Registry& r) {
  StageType t;
  t.name = "outlier_clip";
  t.summary = "k-sigma clip fitted on the prior window (paper eqs. 3-6)";
  t.details =
      "Fits the mean and the sample standard deviation (N-1) of the prior window and clamps the "
      "window to mean +- k_sigma s, one pass. With apply: stream every later sample is clamped "
      "to that band too: the paper's setting, which caps real rotation at k_sigma standard "
      "deviations of the resting noise, so it is for reproduction only.";
  t.params.assign(std::begin(outlier_clip_params::all), std::end(outlier_clip_params::all));
  t.make_lane = [](const ParamValues& v) {
    return std::make_unique<OutlierClipStage>(
        OutlierClipOptions{v.number(outlier_clip_params::k_sigma),
                           v.choice_as<ClipApply>(outlier_clip_params::apply)});
  };
  r.add(std::move(t));
}

}  // namespace driftflow
