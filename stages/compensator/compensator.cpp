// The whole per-lane chain of stages (clip, normalise, C-C, neighbours, AKF) behind one push().
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <variant>

#include <driftflow/compensator.hpp>
#include <driftflow/error.hpp>
#include <driftflow/phase_space.hpp>
#include <driftflow/pipeline.hpp>
#include <driftflow/registry.hpp>

#include "engine/sample_guard.hpp"
#include "engine/saved_model.hpp"

namespace driftflow {

std::string describe_method(const CompensatorOptions& o) {
  std::string s(choice_name(compensator_params::method, o.method));
  if (o.method == Method::akf_psr) {
    s += " (" + o.describe() + ", clip " +
         std::string(choice_name(outlier_clip_params::apply, o.clip_apply)) + ")";
  }
  return s;
}

namespace {

// The one value of set_option() as the source of its field.
class OneValue final : public ParamSource {
 public:
  OneValue(std::string_view name, const ParamValue& v) : name_(name), v_(v) {}
  double number(const ParamSpec& p) const override {
    if (const auto* d = std::get_if<double>(&v_)) return *d;
    const auto* t = std::get_if<std::string>(&v_);
    const int i = t && p.type == ParamType::choice ? choice_index(p, *t) : -1;
    if (i < 0) throw ArgumentError(name_ + ": " + range_text(p) + " expected");
    return i;
  }
  std::string text(const ParamSpec& p) const override {
    if (const auto* t = std::get_if<std::string>(&v_)) return *t;
    throw ArgumentError(name_ + ": " + range_text(p) + " expected, not a number");
  }

 private:
  std::string name_;
  const ParamValue& v_;
};

template <class T>
bool set_in(std::span<const ParamField<T>> fields, T& o, std::string_view name,
            const ParamValue& v) {
  for (const ParamField<T>& f : fields) {
    if (option_name(*f.spec) != name && (f.spec->alias.empty() || f.spec->alias != name)) continue;
    T changed = o;
    f.read(changed, OneValue(name, v));
    const double x = f.number(changed);
    if (f.spec->type == ParamType::choice) {
      if (!(x >= 0 && x < static_cast<double>(f.spec->choices.size()) && x == std::floor(x)))
        throw ArgumentError(std::string(name) + ": " + range_text(*f.spec) + " expected");
    } else if (f.spec->type != ParamType::text &&
               !(f.spec->has_special && f.spec->special_value < 0 && x < 0)) {
      check_param(*f.spec, x);
    }
    o = std::move(changed);
    return true;
  }
  return false;
}

}  // namespace

std::string_view option_name(const ParamSpec& p) {
  return &p == &outlier_clip_params::apply ? "clip_apply" : p.name;
}

void set_option(CompensatorOptions& o, std::string_view name, const ParamValue& v) {
  if (set_in<CompensatorOptions>(compensator_fields, o, name, v)) return;
  if (set_in<AkfParams>(akf_fields, o, name, v)) return;
  option_spec(name);  // throws: no option has that name
}

const ParamSpec& option_spec(std::string_view name) {
  const auto named = [&](const ParamSpec& p) {
    return option_name(p) == name || (!p.alias.empty() && p.alias == name);
  };
  for (const auto& f : compensator_fields)
    if (named(*f.spec)) return *f.spec;
  for (const auto& f : akf_fields)
    if (named(*f.spec)) return *f.spec;
  std::string nearest, all;
  std::size_t best = std::string_view::npos;
  const auto consider = [&](const ParamSpec* p) {
    const std::size_t d = edit_distance(name, option_name(*p));
    if (d < best) best = d, nearest = option_name(*p);
    all.append(all.empty() ? "" : ", ").append(option_name(*p));
  };
  for (const auto& f : compensator_fields) consider(f.spec);
  for (const auto& f : akf_fields) consider(f.spec);
  // A near name is a typing slip ("n_mni"); a far one ("foo", "output": once "the nearest is
  // tau") is no option at all, so the options are listed.
  if (best <= std::max<std::size_t>(2, name.size() / 3))
    throw ArgumentError("unknown option '" + std::string(name) + "'; the nearest is " + nearest);
  throw ArgumentError("unknown option '" + std::string(name) + "'; the options are " + all);
}

void check_read(const CompensatorOptions& o, const std::function<bool(const ParamSpec&)>& given) {
  if (o.method == Method::ar1_kf) {
    // All but the method and the prior window are AKF-PSR's.
    const auto refuse = [&](const ParamSpec& p) {
      if (&p == &compensator_params::method || &p == &compensator_params::n_min || !given(p))
        return;
      throw ArgumentError(std::string(option_name(p)) +
                          " is a parameter of method akf_psr, not of ar1_kf");
    };
    for (const auto& f : compensator_fields) refuse(*f.spec);
    for (const auto& f : akf_fields) refuse(*f.spec);
    return;
  }
  // The akf stage's own check, on the values given (the clip's order is validate()'s).
  ParamValues v(akf_params::all);
  for (const auto& f : akf_fields)
    if (given(*f.spec)) f.write(o, v);
  check_rule_values(v, false);
}

void validate(const CompensatorOptions& o) {
  check_fields<CompensatorOptions>(compensator_fields, o);
  check_fields<AkfParams>(akf_fields, o);
  if (o.method == Method::akf_psr) o.check_rule();
  if (o.method == Method::akf_psr) o.check_behind_clip(o.clip_apply == ClipApply::stream, false);
  if (o.n_max != 0 && o.n_max < o.n_min) {
    throw ArgumentError("n_max = " + std::to_string(o.n_max) +
                        " must be at least n_min = " + std::to_string(o.n_min));
  }
  if (o.l != 0 && o.m != 0) check_neighbour_count(o.m, o.l);
  if (o.m != 0 && o.m > o.m_max) {
    throw ArgumentError("m = " + std::to_string(o.m) +
                        " is above m_max = " + std::to_string(o.m_max));
  }
  // The C-C estimate runs when tau or m is to be estimated: each of its subseries needs
  // kMinSubseriesPoints points at t_max, so a prior too short for a t_max chosen by the caller
  // fails here, not at the last sample of the prior window. The default t_max is lowered to
  // what the prior allows instead (the cc_estimate stage, with a warning in the model).
  if (o.method == Method::akf_psr && (o.tau == 0 || o.m == 0) &&
      o.t_max != cc_params::t_max.default_value &&
      o.n_min / o.t_max < CcEstimate::kMinSubseriesPoints) {
    throw ArgumentError(
        "t_max = " + std::to_string(o.t_max) + " leaves " + std::to_string(o.n_min / o.t_max) +
        " points per C-C subseries for n_min = " + std::to_string(o.n_min) + "; " +
        std::to_string(CcEstimate::kMinSubseriesPoints) + " are needed: t_max <= " +
        std::to_string(o.n_min / CcEstimate::kMinSubseriesPoints) + ", or give tau and m");
  }
}

std::vector<StageConfig> compensator_stages(const CompensatorOptions& o) {
  const Registry& r = builtin_stages();
  std::vector<StageConfig> stages;
  auto add = [&](const char* name) -> ParamValues& {
    StageConfig c;
    c.type = r.find(StageKind::lane, name);
    c.values = ParamValues(c.type->params);
    c.where = std::string("stage ") + name;
    stages.push_back(std::move(c));
    return stages.back().values;
  };
  if (o.method == Method::ar1_kf) {
    // The paper's baseline is fitted on the raw prior, not clipped (spec section 7).
    add("ar1_kf");
    return stages;
  }
  ParamValues& clip = add("outlier_clip");
  clip.set(outlier_clip_params::k_sigma, o.k_sigma);
  clip.set(outlier_clip_params::apply, static_cast<double>(o.clip_apply));
  add("normalise");
  if (o.tau == 0 || o.m == 0) {
    ParamValues& cc = add("cc_estimate");
    // The default t_max is left to the stage, which lowers it for a short prior window and
    // says so; any other value is the caller's.
    if (o.t_max != cc_params::t_max.default_value) cc.set(cc_params::t_max, o.t_max);
    cc.set(cc_params::tau_rule, static_cast<double>(o.tau_rule));
    cc.set(cc_params::m_rule, static_cast<double>(o.m_rule));
    cc.set(cc_params::m_max, o.m_max);
  }
  ParamValues& nb = add("neighbours");
  nb.set(neighbour_params::tau, o.tau);
  nb.set(neighbour_params::m, o.m);
  nb.set(neighbour_params::n_max, o.n_max);
  nb.set(neighbour_params::l, o.l);
  nb.set(neighbour_params::theiler, o.theiler);
  nb.set(neighbour_params::search, static_cast<double>(o.search));
  ParamValues& akf = add("akf");
  write_fields<AkfParams>(akf_fields, o, akf);
  return stages;
}

Compensator::Compensator(const CompensatorOptions& options) : options_(options) {
  validate(options_);
  std::vector<StageRunner> runners;
  for (const StageConfig& c : compensator_stages(options_)) {
    runners.emplace_back(c.type->name, c.type->make_lane(c.values));
  }
  chain_ = std::make_unique<LaneChain>("", static_cast<std::uint64_t>(options_.n_min),
                                       std::move(runners));
  chain_->keep_raw();  // for save(): n_min doubles
  guard_ = std::make_unique<SampleGuard>(1, max_excursion_param.default_value);
}

void Compensator::save(const std::filesystem::path& file, const std::string& lane) const {
  if (!chain_->fitted() && pushed_ >= static_cast<std::uint64_t>(options_.n_min)) {
    throw ArgumentError(
        "cannot save a model: the fit on the prior window failed (the push that completed it "
        "said why)");
  }
  if (!chain_->fitted()) {
    throw ArgumentError("cannot save a model before the prior window is complete (" +
                        std::to_string(pushed_) + " of " + std::to_string(options_.n_min) +
                        " samples)");
  }
  save_model(
      file, *chain_->model(), lane,
      model_options(compensator_stages(options_), static_cast<std::uint64_t>(options_.n_min)));
}

void Compensator::load(const std::filesystem::path& file, const std::string& lane) {
  if (pushed_ > 0) throw ArgumentError("load() a model before the first push()");
  if (chain_->fitted()) {
    throw ArgumentError("a model is loaded already: make a new compensator to load another");
  }
  const SavedModel saved = load_model(
      file, lane,
      model_options(compensator_stages(options_), static_cast<std::uint64_t>(options_.n_min)));
  chain_->fit_on(saved.prior);
  check_refit(saved, *chain_->model(), file);
  for (const double v : saved.prior) guard_->prior(0, v);
}

Compensator::~Compensator() = default;
Compensator::Compensator(Compensator&&) noexcept = default;
Compensator& Compensator::operator=(Compensator&&) noexcept = default;

double Compensator::push(double raw) {
  // A compensator whose fit failed, or whose filter diverged, stays failed: passing raw values
  // on would look like compensation.
  if (failure_) throw Error(*failure_);
  const bool was_ready = chain_->fitted();
  Sample s{raw, raw, 0};
  // As a source holds such a value as a bad row: past the guard it would enter the store of
  // phase points, and the local fits would amplify it until the filter diverged, failing the
  // compensator for good.
  if (!std::isfinite(raw) || (was_ready && !guard_->takes(0, raw, true))) {
    s.flags = Sample::missing;
  } else if (!was_ready) {
    guard_->prior(0, raw);
  }
  ++pushed_;
  try {
    chain_->push({&s, 1});
  } catch (const Error& e) {
    failure_ = e.what();  // a failed fit, or a diverged filter: nothing later is compensated
    throw;
  }
  if (was_ready && (s.flags & Sample::missing)) ++nonfinite_;
  return output_of(s, chain_->model());
}

bool Compensator::ready() const {
  return chain_->fitted();
}
const LaneModel* Compensator::model() const {
  return chain_->model();
}

// The phase space in use: only a chain with the paper's filter has one.
static PhaseSpace space_of(const LaneModel* model) {
  if (model == nullptr || !model->has<AkfPsr>()) return {};
  const PhaseSpace* s = model->find<PhaseSpace>();
  return s ? *s : PhaseSpace{};
}

int Compensator::tau() const {
  return space_of(model()).tau;
}
int Compensator::m() const {
  return space_of(model()).m;
}
int Compensator::l() const {
  return space_of(model()).l;
}
double Compensator::q() const {
  if (const AkfPsr* a = akf()) return a->q();
  if (const Ar1Kalman* k = ar1()) return k->q();
  return std::numeric_limits<double>::quiet_NaN();
}
double Compensator::r() const {
  if (const AkfPsr* a = akf()) return a->r();
  if (const Ar1Kalman* k = ar1()) return k->r();
  return std::numeric_limits<double>::quiet_NaN();
}
const CcResult* Compensator::cc() const {
  return model() ? model()->find<CcResult>() : nullptr;
}
const OutlierClip* Compensator::clip() const {
  return model() ? model()->find<OutlierClip>() : nullptr;
}
const Normaliser* Compensator::normaliser() const {
  return model() ? model()->find<Normaliser>() : nullptr;
}
const AkfPsr* Compensator::akf() const {
  return model() ? model()->find<AkfPsr>() : nullptr;
}
const Ar1Kalman* Compensator::ar1() const {
  return model() ? model()->find<Ar1Kalman>() : nullptr;
}

}  // namespace driftflow
