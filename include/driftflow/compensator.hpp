// driftflow::Compensator: the one class an application needs to compensate one gyro axis,
// sample by sample. It collects the prior window, fits the outlier clip, the normaliser and
// (unless tau and m are given) the C-C estimate on it, then runs AKF-PSR (or the AR(1) Kalman
// baseline) on every later sample.
//
//   driftflow::CompensatorOptions o;   // defaults: n_min 5000, C-C estimate, l = 2m + 2
//   o.n_min = 2000;
//   driftflow::Compensator c(o);
//   for (double raw : samples) out.push_back(c.push(raw));
//
// Threading: a Compensator is owned by one lane and called from one thread at a time; separate
// compensators share nothing, so many lanes run in parallel. The push() that completes the prior
// window runs the C-C estimate, which uses oneTBB tasks in the caller's task arena.
// Lifetime: owns all its state; movable, not copyable.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <driftflow/akf_psr.hpp>
#include <driftflow/ar1_kalman.hpp>
#include <driftflow/cc_estimate.hpp>
#include <driftflow/export.h>
#include <driftflow/neighbour_model.hpp>
#include <driftflow/normaliser.hpp>
#include <driftflow/outlier_clip.hpp>
#include <driftflow/params.hpp>
#include <driftflow/stage.hpp>

DRIFTFLOW_API_BEGIN

namespace driftflow {

// akf_psr: the paper's method. ar1_kf: the paper's baseline, a Kalman filter on an AR(1) model.
enum class Method { akf_psr, ar1_kf };

namespace compensator_params {
inline constexpr std::string_view method_choices[] = {"akf_psr", "ar1_kf"};
inline constexpr ParamSpec method{
    .name = "method",
    .type = ParamType::choice,
    .default_value = 0,
    .choices = method_choices,
    .doc = "akf_psr (the paper's method) or ar1_kf (its AR(1) baseline, the stage ar1_kf)"};
inline constexpr ParamSpec n_min{.name = "n_min",
                                 .type = ParamType::integer,
                                 .unit = "samples",
                                 .min = 500,
                                 .max = 1e8,
                                 .default_value = 5000,
                                 .doc =
                                     "prior samples per lane before compensation starts (>= 7 "
                                     "t_max when tau or m is estimated)"};
inline constexpr const ParamSpec* all[] = {&method, &n_min};
}  // namespace compensator_params

// Plain fields; every default comes from the parameter declarations. The akf stage's (q, r,
// adaptive, min_rate in the lane's units, ...) are those of AkfParams.
struct CompensatorOptions : AkfParams {
  Method method = choice_default<Method>(compensator_params::method);
  int n_min = param_default<int>(compensator_params::n_min);
  int n_max = param_default<int>(neighbour_params::n_max);  // 0 = n_min
  int tau = param_default<int>(neighbour_params::tau);      // 0 = estimate
  int m = param_default<int>(neighbour_params::m);          // 0 = estimate
  int l = param_default<int>(neighbour_params::l);          // 0 = 2m + 2
  ClipApply clip_apply = choice_default<ClipApply>(outlier_clip_params::apply);
  double k_sigma = param_default<double>(outlier_clip_params::k_sigma);
  int t_max = param_default<int>(cc_params::t_max);
  TauRule tau_rule = choice_default<TauRule>(cc_params::tau_rule);
  MRule m_rule = choice_default<MRule>(cc_params::m_rule);
  int m_max = param_default<int>(cc_params::m_max);
  int theiler = param_default<int>(neighbour_params::theiler);
  NeighbourSearch search = choice_default<NeighbourSearch>(neighbour_params::search);
};

// The Compensator's own fields, each tied to its declaration (params.hpp); with akf_fields, every
// field of CompensatorOptions. The tool's flags, the C API and validate() go through them.
inline constexpr ParamField<CompensatorOptions> compensator_fields[] = {
    param_field<compensator_params::method, &CompensatorOptions::method>(),
    param_field<compensator_params::n_min, &CompensatorOptions::n_min>(),
    param_field<neighbour_params::n_max, &CompensatorOptions::n_max>(),
    param_field<neighbour_params::tau, &CompensatorOptions::tau>(),
    param_field<neighbour_params::m, &CompensatorOptions::m>(),
    param_field<neighbour_params::l, &CompensatorOptions::l>(),
    param_field<outlier_clip_params::apply, &CompensatorOptions::clip_apply>(),
    param_field<outlier_clip_params::k_sigma, &CompensatorOptions::k_sigma>(),
    param_field<cc_params::t_max, &CompensatorOptions::t_max>(),
    param_field<cc_params::tau_rule, &CompensatorOptions::tau_rule>(),
    param_field<cc_params::m_rule, &CompensatorOptions::m_rule>(),
    param_field<cc_params::m_max, &CompensatorOptions::m_max>(),
    param_field<neighbour_params::theiler, &CompensatorOptions::theiler>(),
    param_field<neighbour_params::search, &CompensatorOptions::search>(),
};

// An option's name among all of CompensatorOptions: its declaration's, but "clip_apply" for the
// clip's apply, which sits here beside other stages' parameters. The tool's flags (--clip-apply),
// set_option() and the Python package's keywords use it.
std::string_view option_name(const ParamSpec& p);

// The method and its settings in a line, as `driftflow filter` prints them:
// "akf_psr (transition paper, adaptive none, clip stream)" or "ar1_kf".
std::string describe_method(const CompensatorOptions& options);

// Sets one option by its declared name or alias ("min_rate", "fading_factor", "b"), as a
// pipeline's YAML or a binding's keyword arguments name it, after GNU Radio 4's settings by
// name: a number for an integer, a real or a choice (also given by its name, "local_linear"),
// a text for the rule. Throws driftflow::Error naming the option for an unknown name (with the
// nearest one), a value of the wrong kind or one outside the declared range.
void set_option(CompensatorOptions& options, std::string_view name, const ParamValue& value);

// The declaration of the option `name` (its name, option_name() or alias); an ArgumentError
// naming the nearest option for an unknown name.
const ParamSpec& option_spec(std::string_view name);

// Checks every field against its declaration and the cross-field rules (n_max >= n_min,
// l > m + 1 when both are given); throws driftflow::Error naming the parameter.
void validate(const CompensatorOptions& options);

// For options a caller gave by name (`given`: whether an option was given), that the
// configuration reads each of them, as a pipeline's YAML is checked: with method ar1_kf only
// the method and n_min; a rule's parameter only with that rule; ridge only with transition
// local_linear. Throws ArgumentError naming the first one it would ignore.
void check_read(const CompensatorOptions& options,
                const std::function<bool(const ParamSpec&)>& given);

class SampleGuard;

class Compensator {
 public:
  // Validates the options (see validate()).
  explicit Compensator(const CompensatorOptions& options = {});
  ~Compensator();
  Compensator(Compensator&&) noexcept;
  Compensator& operator=(Compensator&&) noexcept;

  // One raw sample in, in the input's units. During the prior window (the first n_min samples)
  // returns `raw` unchanged; the push that completes it fits the model. Afterwards returns the
  // compensated value. A non-finite sample after the prior window, or one more than 1e6
  // half-ranges of the prior window from its middle (the sources' max_excursion: no reading of
  // a gyro, a garbled 1e20 that would make the filter diverge), returns NaN and advances the
  // filter on its prediction alone (counted in nonfinite()). Throws driftflow::Error, with
  // Error::sample() set, for a non-finite sample inside the prior window, and for a prior the
  // method cannot use (constant, too short for the phase space), and for a runaway output (the
  // filter diverged, AkfPsr::update; Error::sample() is then the lane's sample). After an error
  // every later push() throws the same error: the compensator is failed, not compensating.
  double push(double raw);

  // True once the prior window is complete and the model is fitted.
  bool ready() const;
  std::uint64_t samples() const { return pushed_; }
  std::uint64_t nonfinite() const { return nonfinite_; }  // and beyond max_excursion
  const CompensatorOptions& options() const { return options_; }

  // The model in use; valid when ready(). For ar1_kf, tau, m and l are 0 and q, r are the AR(1)
  // filter's, in input units squared; for akf_psr q and r are in normalised units squared.
  int tau() const;
  int m() const;
  int l() const;
  double q() const;
  double r() const;
  // The C-C estimate, when tau or m were estimated; nullptr otherwise.
  const CcResult* cc() const;
  const OutlierClip* clip() const;
  const Normaliser* normaliser() const;
  const AkfPsr* akf() const;
  const Ar1Kalman* ar1() const;
  // Everything the lane's stages learnt on the prior window; nullptr before ready().
  const LaneModel* model() const;

  // Saved models (docs/MODELS.md). save() writes the fitted model to `file` atomically (under
  // a temporary name, renamed when complete); it throws Error before ready(). load(), before
  // the first push(), fits the stages on the saved window: the next push() is compensated,
  // bit for bit as this compensator would compensate it after pushing that window itself.
  // It throws Error, saying which, for a model of another driftflow version, another lane
  // name or other options, and for one whose fitted values this build does not reproduce.
  // `lane` is the name the model is saved under.
  void save(const std::filesystem::path& file, const std::string& lane = "compensator") const;
  void load(const std::filesystem::path& file, const std::string& lane = "compensator");

 private:
  CompensatorOptions options_;
  std::unique_ptr<LaneChain> chain_;
  std::unique_ptr<SampleGuard> guard_;  // the prior window's range, for max_excursion
  std::uint64_t pushed_ = 0;
  std::uint64_t nonfinite_ = 0;
  std::optional<std::string> failure_;  // the fit's error, once it failed
};

struct StageConfig;
// The lane stages that a Compensator with these options runs, in order, as pipeline stage
// configurations of the built-in types: outlier_clip, normalise, cc_estimate (unless tau and m
// are given), neighbours, akf; or ar1_kf alone. `driftflow filter` runs the same list.
std::vector<StageConfig> compensator_stages(const CompensatorOptions& options);

}  // namespace driftflow

DRIFTFLOW_API_END
