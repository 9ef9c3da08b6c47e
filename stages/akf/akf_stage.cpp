#include "akf/akf_stage.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <variant>

#include <driftflow/adaptive_rule.hpp>
#include <driftflow/error.hpp>
#include <driftflow/normaliser.hpp>
#include <driftflow/outlier_clip.hpp>
#include <driftflow/phase_space.hpp>

#include "engine/builtin.hpp"

namespace driftflow {

void AkfStage::fit(LaneModel& model) {
  std::optional<AnyNeighbourModel> index = model.take<AnyNeighbourModel>();
  const PhaseSpace* space = model.find<PhaseSpace>();
  if (!index || index->index() == 0 || space == nullptr) {
    throw Error("no neighbour model: the akf stage needs a neighbours stage before it");
  }
  AkfPsrOptions a;
  a.tau = space->tau;
  a.m = space->m;
  a.l = space->l;
  std::visit(
      [&](const auto& nm) {
        if constexpr (!std::is_same_v<std::decay_t<decltype(nm)>, std::monostate>) {
          a.n_max = nm.n_max();
          a.theiler = nm.theiler();
          a.search = nm.search();
        }
      },
      *index);
  // Parameters in the lane's units (min_rate): the filter works on normalised values.
  const Normaliser* norm = model.find<Normaliser>();
  static_cast<AkfParams&>(a) = options_.in_normalised_units(norm ? norm->scale() : 1.0);
  a.rule_values = options_.values;
  const OutlierClip* clip = model.find<OutlierClip>();
  a.check_behind_clip(clip && clip->apply_to() == ClipApply::stream, true);
  akf_.emplace(model.prior, a, std::move(*index));
  model.lend(*akf_);
  model.figures["q"] = akf_->q();
  model.figures["r"] = akf_->r();
}

void AkfStage::process(std::span<Sample> samples, std::uint64_t first) {
  for (std::size_t i = 0; i < samples.size(); ++i) {
    Sample& s = samples[i];
    try {
      if (s.flags & Sample::missing) {
        akf_->predict_only();
        s.value = std::numeric_limits<double>::quiet_NaN();
      } else {
        s.value = akf_->update(s.value);
      }
    } catch (const Error& e) {
      throw Error(e.what(), first + i);  // a runaway output or measurement: name the sample
    }
  }
}

void builtin::register_akf(Registry& r) {
  StageType t;
  t.name = "akf";
  t.summary = "local transition matrix and adaptive Kalman update per sample (eqs. 21-27)";
  t.details =
      "For each sample: the l nearest library points of the current phase point, the transition "
      "matrix (paper: A = X_k X_bar^T / X_bar^T X_bar; local_linear: a ridge least-squares fit), "
      "the Kalman prediction and update with the measured phase vector, and the output stored "
      "as the next a-priori value. Defaults Q = q I, R = r I, P_0 = r I from the prior window "
      "(paper eqs. 23-27, docs/ALGORITHM.md); sage_husa adapts R from the innovations; motion "
      "tests "
      "each sample against the rest model and lets what it cannot explain through as motion. "
      "rest_level (the default) outputs the rest level at rest, the in-run bias tracked, and "
      "while it detects a rotation (a sample beyond motion_gate, or a persistent offset of at "
      "least min_rate, found by a two-sided CUSUM) the measurement with that drift removed; "
      "under it the Kalman step does not make the output (docs/MOTION.md). Needs neighbours "
      "before it.";
  t.params.assign(std::begin(akf_params::all), std::end(akf_params::all));
  t.check = [](const ParamValues& v, const StageCheck& c) {
    // The clip before it, if any: a rule that lets motion through cannot follow a stream clip.
    // Both are in the YAML, so refused here with their place, not after the prior window is
    // read and fitted.
    const auto clip = std::find(c.before.rbegin(), c.before.rend(), "outlier_clip");
    const auto k = static_cast<std::size_t>(c.before.rend() - clip) - 1;
    const bool stream =
        clip != c.before.rend() && k < c.before_values.size() &&
        c.before_values[k].has(outlier_clip_params::apply) &&
        c.before_values[k].choice_as<ClipApply>(outlier_clip_params::apply) == ClipApply::stream;
    check_rule_values(v, stream);
    // Each akf takes the index of a neighbours stage before it; one index serves one filter.
    const auto built = std::count(c.before.begin(), c.before.end(), "neighbours");
    const auto taken = std::count(c.before.begin(), c.before.end(), "akf");
    if (built == 0) {
      throw Error("akf needs a neighbours stage before it (the phase space and its index)");
    }
    if (built <= taken) {
      throw Error(
          "akf needs a neighbours stage of its own before it: the one before is taken "
          "by the akf before this one");
    }
  };
  t.make_lane = [](const ParamValues& v) {
    AkfStageOptions o;
    read_fields<AkfParams>(akf_fields, o, ValuesSource(v));
    o.values = v;
    return std::make_unique<AkfStage>(o);
  };
  r.add(std::move(t));
}

}  // namespace driftflow
