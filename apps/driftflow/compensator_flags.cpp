// The compensator's flags of `driftflow filter` and `driftflow motion`.
#include "compensator_flags.hpp"

#include <driftflow/error.hpp>
#include <driftflow/registry.hpp>

namespace driftflow::cli {

// The filter's flags, each from its parameter declaration. The clip's `apply` is --clip-apply
// here, where it sits beside other stages' parameters.
void add_compensator_flags(ParamFlags& f, CLI::App& app) {
  f.add(app, compensator_params::method);
  f.add(app, compensator_params::n_min);
  f.add(app, neighbour_params::n_max);
  f.add(app, neighbour_params::tau);
  f.add(app, neighbour_params::m);
  f.add(app, neighbour_params::l);
  f.add(app, akf_params::transition);
  f.add(app, akf_params::adaptive);
  f.add(app, outlier_clip_params::apply, "clip-apply");
  f.add(app, outlier_clip_params::k_sigma);
  f.add(app, akf_params::q);
  f.add(app, akf_params::r);
  f.add(app, akf_params::p0);
  f.add_all(app, cc_params::all);
  f.add(app, neighbour_params::theiler);
  f.add(app, neighbour_params::search);
  f.add(app, akf_params::ridge);
  f.add(app, akf_params::b);
  f.add(app, akf_params::r_bound);
  f.add(app, akf_params::motion_gate);
  f.add(app, akf_params::rest_hold);
  f.add(app, akf_params::min_rate);
}

// The parameters of AKF-PSR alone; with --method ar1-kf they would be silently ignored.
constexpr const ParamSpec* kAkfOnly[] = {&neighbour_params::n_max,
                                         &neighbour_params::tau,
                                         &neighbour_params::m,
                                         &neighbour_params::l,
                                         &akf_params::transition,
                                         &akf_params::adaptive,
                                         &outlier_clip_params::apply,
                                         &outlier_clip_params::k_sigma,
                                         &akf_params::q,
                                         &akf_params::r,
                                         &akf_params::p0,
                                         &cc_params::t_max,
                                         &cc_params::tau_rule,
                                         &cc_params::m_rule,
                                         &cc_params::m_max,
                                         &neighbour_params::theiler,
                                         &neighbour_params::search,
                                         &akf_params::ridge,
                                         &akf_params::b,
                                         &akf_params::r_bound,
                                         &akf_params::motion_gate,
                                         &akf_params::rest_hold,
                                         &akf_params::min_rate};

CompensatorOptions compensator_options(const ParamFlags& f) {
  CompensatorOptions o;
  o.method = f.choice_as<Method>(compensator_params::method);
  o.n_min = f.integer(compensator_params::n_min);
  o.n_max = f.integer(neighbour_params::n_max);
  o.tau = f.integer(neighbour_params::tau);
  o.m = f.integer(neighbour_params::m);
  o.l = f.integer(neighbour_params::l);
  o.transition = f.choice_as<Transition>(akf_params::transition);
  o.adaptive = f.rule(akf_params::adaptive);
  o.clip_apply = f.choice_as<ClipApply>(outlier_clip_params::apply);
  o.k_sigma = f.number(outlier_clip_params::k_sigma);
  o.q = f.number(akf_params::q);
  o.r = f.number(akf_params::r);
  o.p0 = f.number(akf_params::p0);
  o.t_max = f.integer(cc_params::t_max);
  o.tau_rule = f.choice_as<TauRule>(cc_params::tau_rule);
  o.m_rule = f.choice_as<MRule>(cc_params::m_rule);
  o.m_max = f.integer(cc_params::m_max);
  o.theiler = f.integer(neighbour_params::theiler);
  o.search = f.choice_as<NeighbourSearch>(neighbour_params::search);
  o.ridge = f.number(akf_params::ridge);
  o.b = f.number(akf_params::b);
  o.r_bound = f.number(akf_params::r_bound);
  o.motion_gate = f.number(akf_params::motion_gate);
  o.rest_hold = f.integer(akf_params::rest_hold);
  o.min_rate = f.number(akf_params::min_rate);
  // The cross-field rules, with the flags' names.
  if (o.method == Method::ar1_kf) {
    for (const ParamSpec* p : kAkfOnly) {
      if (f.given(*p)) throw Error(f.flag(*p) + " applies to --method akf-psr only");
    }
  }
  // A t_max given that cannot work is refused; without one, the default is lowered to what
  // --n-min allows (the cc_estimate stage does it, and its warning says so).
  if (o.method == Method::akf_psr && (o.tau == 0 || o.m == 0) && f.given(cc_params::t_max)) {
    check_cc_fits(o.n_min, o.t_max);
  }
  if (o.n_max != 0 && o.n_max < o.n_min) {
    throw Error("--n-max " + std::to_string(o.n_max) + " must be at least --n-min " +
                std::to_string(o.n_min));
  }
  if (o.l != 0 && o.m != 0 && o.l <= o.m + 1) {
    throw Error("--l " + std::to_string(o.l) + " must be greater than m + 1 = " +
                std::to_string(o.m + 1) + " (the paper's condition on the neighbours)");
  }
  validate(o);
  return o;
}

}  // namespace driftflow::cli
