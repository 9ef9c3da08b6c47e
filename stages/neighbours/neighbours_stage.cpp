#include "neighbours/neighbours_stage.hpp"

#include <algorithm>
#include <variant>

#include <driftflow/cc_estimate.hpp>
#include <driftflow/error.hpp>
#include <driftflow/phase_space.hpp>

#include "engine/builtin.hpp"

namespace driftflow {

void NeighboursStage::fit(LaneModel& model) {
  const NeighboursOptions& o = options_;
  const PhaseSpace* estimated = model.find<PhaseSpace>();
  const int tau = o.tau != 0 ? o.tau : estimated ? estimated->tau : 0;
  if (tau == 0) {
    throw Error(
        "tau is auto, but no stage before this one estimated it: put cc_estimate "
        "before neighbours, or give tau and m");
  }
  int m = o.m;
  if (m == 0) {
    // With a given tau the dimension follows the delay window: m = tau_w / tau + 1 (eq. 12).
    if (const CcResult* cc = model.find<CcResult>()) {
      m = tau == cc->tau ? cc->m : CcEstimate(cc->options).dimension(cc->tau_w, tau);
    } else if (estimated) {
      m = estimated->m;
    }
  }
  if (m == 0) {
    throw Error(
        "m is auto, but no stage before this one estimated it: put cc_estimate before "
        "neighbours, or give m");
  }
  const std::size_t prior = model.prior.size();
  const int n_max = o.n_max != 0 ? o.n_max : static_cast<int>(prior);
  if (static_cast<std::size_t>(n_max) < prior) {
    throw Error("n_max = " + std::to_string(n_max) + " is smaller than the prior window (" +
                std::to_string(prior) + " samples); n_max >= the prior");
  }
  const int l = o.l != 0 ? o.l : 2 * m + 2;
  check_phase_space(m, tau, l, o.theiler, prior);
  AnyNeighbourModel& index = model.put(make_neighbour_model(m, tau, n_max, o.theiler, o.search));
  std::visit(
      [&](auto& nm) {
        if constexpr (!std::is_same_v<std::decay_t<decltype(nm)>, std::monostate>) {
          for (double v : model.prior) nm.push(v);
        }
      },
      index);
  model.put(PhaseSpace{.tau = tau, .m = m, .l = l});
  model.figures["tau"] = tau;
  model.figures["m"] = m;
  model.figures["l"] = l;
  model.figures["n_max"] = n_max;
}

void builtin::register_neighbours(Registry& r) {
  StageType t;
  t.name = "neighbours";
  t.summary = "phase-space store and exact l-nearest-neighbour index (eqs. 1, 18-20)";
  t.details =
      "Embeds the prior window with lag tau in dimension m, keeps at most n_max values (the "
      "oldest leave first) and indexes the phase points in incremental nanoflann KD-trees. "
      "tau and m come from cc_estimate unless given. The akf stage after it runs the "
      "per-sample search, because each search needs the previous output.";
  t.params.assign(std::begin(neighbour_params::all), std::end(neighbour_params::all));
  t.check = [](const ParamValues& v, const StageCheck& c) {
    const bool estimated =
        std::find(c.before.begin(), c.before.end(), "cc_estimate") != c.before.end();
    if ((v.integer(neighbour_params::tau) == 0 || v.integer(neighbour_params::m) == 0) &&
        !estimated) {
      throw Error(
          "tau and m are auto, but no cc_estimate stage comes before: add one, or give "
          "tau and m");
    }
    const int n_max = v.integer(neighbour_params::n_max);
    if (n_max != 0 && static_cast<std::uint64_t>(n_max) < c.n_min) {
      throw Error("n_max = " + std::to_string(n_max) + " must be at least the prior (" +
                  std::to_string(c.n_min) + ")");
    }
    const int m = v.integer(neighbour_params::m), l = v.integer(neighbour_params::l);
    if (m != 0 && l != 0) check_neighbour_count(m, l);
  };
  t.make_lane = [](const ParamValues& v) {
    NeighboursOptions o;
    o.tau = v.integer(neighbour_params::tau);
    o.m = v.integer(neighbour_params::m);
    o.n_max = v.integer(neighbour_params::n_max);
    o.l = v.integer(neighbour_params::l);
    o.theiler = v.integer(neighbour_params::theiler);
    o.search = v.choice_as<NeighbourSearch>(neighbour_params::search);
    return std::make_unique<NeighboursStage>(o);
  };
  r.add(std::move(t));
}

}  // namespace driftflow
