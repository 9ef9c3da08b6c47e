// The despike plugin: MedianDespike as the lane stage `despike.median`, and the plugin's entry
// point. Put it first in a pipeline, before outlier_clip, so later stages fit on a prior
// window without glitches:
//
//   plugins: [libdespike.so]
//   stages:
//     - {type: despike.median, window: 7, threshold: 6}
//     - {type: outlier_clip}
//     ...
#include <memory>
#include <stdexcept>
#include <string>

#include <driftflow/plugin.hpp>

#include "median_despike.hpp"

namespace despike {

namespace params {
using driftflow::ParamSpec;
using driftflow::ParamType;
inline constexpr ParamSpec window{.name = "window",
                                  .type = ParamType::integer,
                                  .unit = "samples",
                                  .min = 3,
                                  .max = 255,
                                  .default_value = 7,
                                  .doc = "samples in the median window, the current one included"};
inline constexpr ParamSpec threshold{.name = "threshold",
                                     .type = ParamType::real,
                                     .unit = "sigma",
                                     .min = 1,
                                     .max = 1000,
                                     .default_value = 6,
                                     .doc =
                                         "a sample further than this many noise sigmas (MAD of the "
                                         "prior) from the median is a spike"};
inline constexpr const ParamSpec* all[] = {&window, &threshold};
}  // namespace params

class DespikeStage final : public driftflow::LaneStage {
 public:
  explicit DespikeStage(const driftflow::ParamValues& v)
      : filter_(v.integer(params::window), v.number(params::threshold)) {}

  // Fits the noise scale, then cleans the prior window itself so that the stages after this
  // one fit on what they will see afterwards.
  void fit(driftflow::LaneModel& model) override {
    try {
      filter_.fit(model.prior);
    } catch (const std::invalid_argument& e) {
      throw driftflow::Error(std::string("despike.median: ") + e.what());
    }
    for (double& x : model.prior) x = filter_.step(x);
    model.figures["despike_sigma"] = filter_.sigma();
    model.figures["despike_prior_replaced"] = static_cast<double>(filter_.replaced());
  }

  void process(std::span<driftflow::Sample> samples, std::uint64_t) override {
    for (driftflow::Sample& s : samples) {
      if (!(s.flags & driftflow::Sample::missing)) s.value = filter_.step(s.value);
    }
  }

 private:
  MedianDespike filter_;
};

void register_stages(driftflow::PluginRegistrar& r) {
  driftflow::StageType t;
  t.name = "despike.median";
  t.kind = driftflow::StageKind::lane;
  t.summary = "replaces isolated spikes (serial glitches) by the median of the last samples";
  t.details =
      "A causal Hampel filter: a sample further than threshold noise sigmas from the median of "
      "the last `window` inputs is replaced by that median; sigma is 1.4826 times the median "
      "absolute deviation of the prior window. No delay. A run of more than (window - 1) / 2 "
      "outlying samples passes, as a real step should. Put it before outlier_clip.";
  t.params.assign(std::begin(params::all), std::end(params::all));
  t.make_lane = [](const driftflow::ParamValues& v) { return std::make_unique<DespikeStage>(v); };
  r.add(std::move(t));
}

}  // namespace despike

#ifndef DESPIKE_VERSION
#define DESPIKE_VERSION "0.0.0"
#endif
DRIFTFLOW_PLUGIN("despike", DESPIKE_VERSION, "causal median spike removal for serial glitches",
                 despike::register_stages)
