// The AKF-PSR filter of one lane, in normalised units (paper eqs. 18-27; spec sections 4-6):
// neighbours of the current phase point, a local transition matrix, and a Kalman update whose
// output is stored back as the next a-priori value.
//
// Per sample k -> k+1:
//   X_k  = the newest phase point of the store; X_bar, X_bar+ = means of its l nearest library
//          points and of their successors (eqs. 18-20)
//   paper:        A = X_k X_bar^T / (X_bar^T X_bar)   (eq. 21, read as a pseudo-inverse)
//                 X- = A X_bar+                       (eq. 22)
//   local_linear: A = argmin sum ||(P_{j+1} - X_bar+) - A (P_j - X_bar)||^2 + lambda ||A||^2,
//                 lambda = ridge * trace; X- = X_bar+ + A (X_k - X_bar)
//   P- = A P A^T + Q                                  (eq. 23)
//   Z  = [z_{k+1-span}, ..., z_{k+1-tau}, z_{k+1}]: measured values (eq. 26)
//   K  = P- (P- + R)^-1, by a Cholesky solve          (eq. 24)
//   X+ = X- + K (Z - X-)                              (eq. 25)
//   P  = (I - K) P-                                   (eq. 27)
//   output = last component of X+, appended to the store.
// The adaptive rule chosen by name (include/driftflow/adaptive_rule.hpp) is called at fixed
// points of this step: it may let a measurement pass as motion, restart P, adapt R, set the
// gain, or map the output; `none` does none of these (the paper), and a rule that makes every
// output itself (rest_level) gets no neighbour model and no Kalman step at all.
// Defaults (spec section 5): R = r I with r = sample variance of the normalised prior;
// Q = q I with q = residual variance of an AR(1) least-squares fit of the demeaned normalised
// prior; P_0 = r I.
//
// Threading: an AkfPsr is owned by one lane and called from one thread at a time; separate
// filters share nothing. Lifetime: owns all its state; movable, not copyable.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <utility>

#include <driftflow/export.h>
#include <driftflow/neighbour_model.hpp>
#include <driftflow/params.hpp>

DRIFTFLOW_API_BEGIN

namespace driftflow {

// paper: the reproduction reading of eq. 21 (rank one). local_linear: a ridge least-squares
// affine fit over the neighbours, the reading that the condition l > m + 1 points to.
enum class Transition { paper, local_linear };
// The adaptive rule is chosen by name (include/driftflow/adaptive_rule.hpp): none, sage_husa,
// motion, rest_level, or one a plugin registered. The built-in ones have an enum too, as in
// 0.1.0, so `o.adaptive = Adaptive::none` still reads as it did.
enum class Adaptive { none, sage_husa, motion, rest_level };
class RuleName {
 public:
  RuleName(Adaptive a);  // implicit, like the enum field it replaces
  RuleName(std::string name) : name_(std::move(name)) {}
  RuleName(const char* name) : name_(name) {}
  const std::string& str() const { return name_; }
  friend bool operator==(const RuleName& a, const RuleName& b) { return a.name_ == b.name_; }

 private:
  std::string name_;
};
// True when the rule lets motion through the filter (and so cannot run behind a stream clip);
// throws driftflow::Error for an unknown name.
bool lets_motion_through(const RuleName& rule);
// The one rule between the adaptive rule and the outlier clip, checked where the Compensator's
// options and a pipeline's akf stage are: a rule that lets motion through cannot run behind a
// clip of every sample (apply: stream), which caps all motion at k_sigma of the resting prior.
// Throws driftflow::Error; `in_yaml` words the message as a pipeline's keys ("adaptive: motion",
// "outlier_clip with apply: stream"), else as the options' fields ("clip_apply = stream").
void check_rule_behind_clip(const RuleName& rule, bool stream_clip, bool in_yaml);

namespace akf_params {
inline constexpr std::string_view transition_choices[] = {"paper", "local_linear"};
inline constexpr ParamSpec transition{
    .name = "transition",
    .type = ParamType::choice,
    .default_value = 0,
    .choices = transition_choices,
    .doc = "transition matrix: paper (eq. 21 as pseudo-inverse) or local_linear (ridge fit)"};
inline constexpr ParamSpec adaptive{
    .name = "adaptive",
    .type = ParamType::text,
    .doc =
        "the adaptive rule, by name: rest_level (the rest level at rest, the in-run bias "
        "tracked; keeps every rotation it detects), motion (a smoothed copy of the noise at "
        "rest, lets fast motion through), none (fixed Q, R: the paper), sage_husa (adapt R), "
        "or a rule a plugin registered",
    .default_string = "rest_level"};
inline constexpr ParamSpec q{.name = "q",
                             .type = ParamType::real,
                             .unit = "normalised^2",
                             .min = 0,
                             .max = 1e6,
                             .default_value = 0,
                             .doc = "process noise variance, Q = q I (eq. 23)",
                             .has_special = true,
                             .special_value = -1,
                             .special_doc = "AR(1) residual variance of the normalised prior"};
inline constexpr ParamSpec r{.name = "r",
                             .type = ParamType::real,
                             .unit = "normalised^2",
                             .min = 1e-300,
                             .max = 1e6,
                             .default_value = 0,
                             .doc = "measurement noise variance, R = r I (eq. 24)",
                             .has_special = true,
                             .special_value = -1,
                             .special_doc = "variance of the normalised prior"};
inline constexpr ParamSpec p0{.name = "p0",
                              .type = ParamType::real,
                              .unit = "normalised^2",
                              .min = 0,
                              .max = 1e6,
                              .default_value = 0,
                              .doc = "initial state covariance, P_0 = p0 I",
                              .has_special = true,
                              .special_value = -1,
                              .special_doc = "r"};
inline constexpr ParamSpec ridge{.name = "ridge",
                                 .type = ParamType::real,
                                 .min = 0,
                                 .max = 1,
                                 .default_value = 1e-6,
                                 .doc = "local_linear: ridge lambda as a fraction of trace(D D^T)"};
// The paper's b (Sage-Husa's forgetting factor); "b" is still accepted.
inline constexpr ParamSpec fading_factor{
    .name = "fading_factor",
    .type = ParamType::real,
    .min = 0.5,
    .max = 0.99999,
    .default_value = 0.97,
    .doc = "sage_husa: fading factor b, d_k = (1-b) / (1-b^(k+1))",
    .alias = "b"};
inline constexpr ParamSpec r_bound{
    .name = "r_bound",
    .type = ParamType::real,
    .min = 1,
    .max = 1e6,
    .default_value = 10,
    .doc = "sage_husa: the eigenvalues of R stay within [r / r_bound, r * r_bound]"};
inline constexpr ParamSpec motion_gate{
    .name = "motion_gate",
    .type = ParamType::real,
    .unit = "chi2 (1 dof)",
    .min = 1,
    .max = 1e6,
    .default_value = 16,
    .doc = "motion: a squared innovation or offset from rest, in variances, above this is motion"};
inline constexpr ParamSpec rest_hold{
    .name = "rest_hold",
    .type = ParamType::integer,
    .unit = "samples",
    .min = 1,
    .max = 1e6,
    .default_value = 10,
    .doc = "motion: samples in a row at the rest level before compensation resumes"};
inline constexpr ParamSpec min_rate{
    .name = "min_rate",
    .type = ParamType::real,
    .unit = "lane units",
    .min = 1e-300,  // above 0, the special value ("auto")
    .max = 1e12,
    .default_value = 0,
    .doc =
        "rest_level: a persistent rate of at least this is rotation and kept (at the default, "
        "found in about 90 samples); slower change at rest is bias drift and removed",
    .has_special = true,
    .special_value = 0,
    .special_doc = "half the prior's long-run std, sigma sqrt((1 + phi) / (1 - phi))"};
inline constexpr const ParamSpec* all[] = {
    &transition,    &adaptive, &q,           &r,         &p0,      &ridge,
    &fading_factor, &r_bound,  &motion_gate, &rest_hold, &min_rate};
}  // namespace akf_params

// The akf stage's parameters as fields, each declared once, with its default from its
// declaration above: AkfPsrOptions, the akf stage and CompensatorOptions derive from it, and
// akf_fields ties each field to its declaration, for YAML, the tool's flags, the Compensator's
// stage list and the checks.
struct AkfParams {
  Transition transition = choice_default<Transition>(akf_params::transition);
  RuleName adaptive{std::string(akf_params::adaptive.default_string)};
  double q = param_default<double>(akf_params::q);    // negative = default (spec section 5)
  double r = param_default<double>(akf_params::r);    // negative = default
  double p0 = param_default<double>(akf_params::p0);  // negative = r
  double ridge = param_default<double>(akf_params::ridge);
  double fading_factor = param_default<double>(akf_params::fading_factor);
  double r_bound = param_default<double>(akf_params::r_bound);
  double motion_gate = param_default<double>(akf_params::motion_gate);
  int rest_hold = param_default<int>(akf_params::rest_hold);
  // rest_level; 0: half the prior's long-run std. In the lane's units where a lane is given
  // (the akf stage, CompensatorOptions); AkfPsr works on normalised values and takes it so.
  double min_rate = param_default<double>(akf_params::min_rate);

  // What the chosen rule does, asked of the options rather than of the rule's name (each
  // throws driftflow::Error for a rule that is not registered).
  const std::string& rule() const { return adaptive.str(); }
  // The rule is registered (a plugin's once its plugin is loaded); else an ArgumentError naming
  // the parameter and the rules there are.
  void check_rule() const;
  bool lets_motion_through() const;  // and so cannot run behind a stream clip
  bool outputs_rest_level() const;   // rest_level: at rest the output is the rest level
  // check_rule_behind_clip() for the chosen rule.
  void check_behind_clip(bool stream_clip, bool in_yaml) const;
  // No adaptive rule: the paper's fixed filter (eqs. 23-25) at these values.
  void use_fixed_filter();
  // The choices, as `driftflow filter` prints them: "transition paper, adaptive none".
  std::string describe() const;
  // The same options with each parameter declared in "lane units" (min_rate) divided by
  // `scale`, the normaliser's: the filter works on normalised values.
  AkfParams in_normalised_units(double scale) const;
};

// True for the declaration that names the adaptive rule (the C API gives it as an index, `driftflow
// stages` lists the rules beside it).
bool is_rule_choice(const ParamSpec& p);
// An akf stage's values: the rule they name is known (a plugin's once its plugin is loaded), a
// rule's own parameter is given only with that rule (a built-in rule's too, and ridge only with
// transition local_linear), and a rule that lets motion through does not follow a stream clip
// (`stream_clip`: an outlier_clip with apply: stream before it). Throws driftflow::Error.
void check_rule_values(const ParamValues& values, bool stream_clip);
// For the built-in rule `chosen` ("" for a plugin's, which is given AkfPsrOptions whole and may
// read any): no parameter that only other built-in rules read is given (rules.cpp).
void check_builtin_rule_params(const ParamValues& values, std::string_view chosen);

inline constexpr ParamField<AkfParams> akf_fields[] = {
    param_field<akf_params::transition, &AkfParams::transition>(),
    param_field<akf_params::adaptive, &AkfParams::adaptive>(),
    param_field<akf_params::q, &AkfParams::q>(),
    param_field<akf_params::r, &AkfParams::r>(),
    param_field<akf_params::p0, &AkfParams::p0>(),
    param_field<akf_params::ridge, &AkfParams::ridge>(),
    param_field<akf_params::fading_factor, &AkfParams::fading_factor>(),
    param_field<akf_params::r_bound, &AkfParams::r_bound>(),
    param_field<akf_params::motion_gate, &AkfParams::motion_gate>(),
    param_field<akf_params::rest_hold, &AkfParams::rest_hold>(),
    param_field<akf_params::min_rate, &AkfParams::min_rate>()};

// The filter as the paper's experiment ran it: the pseudo-inverse transition (eq. 21) and no
// adaptive rule; every other parameter its default. (The default rule, rest_level, differs:
// it keeps rotation, docs/MOTION.md.)
inline AkfParams paper_filter() {
  AkfParams p;
  p.transition = Transition::paper;
  p.adaptive = Adaptive::none;
  return p;
}

struct AkfPsrOptions : AkfParams {
  int tau = 1;                                      // lag, >= 1
  int m = 2;                                        // embedding dimension, 2..5
  int l = param_default<int>(neighbour_params::l);  // 0 = 2m + 2
  int n_max = 0;                                    // 0 = the prior's length
  int theiler = param_default<int>(neighbour_params::theiler);
  NeighbourSearch search = choice_default<NeighbourSearch>(neighbour_params::search);
  // The akf stage's values, where a plugin's rule finds its own parameters (empty: defaults).
  ParamValues rule_values = ParamValues();
};

class AdaptiveRule;
struct RuleType;

class AkfPsr {
 public:
  // `prior`: the clipped, normalised prior window. The store starts with its last n_max values
  // and the measurement history with its last (m-1) tau + 1. Throws driftflow::Error for bad
  // options (l <= m + 1, m outside 2..5, n_max below the prior's length, ...) or a prior too
  // short for the phase space.
  AkfPsr(std::span<const double> prior, const AkfPsrOptions& options);
  // The same with a neighbour model built beforehand (by the neighbours stage): it must hold
  // the prior's last n_max values and match m, tau and n_max of the options, or this throws.
  AkfPsr(std::span<const double> prior, const AkfPsrOptions& options, AnyNeighbourModel neighbours);
  ~AkfPsr();
  AkfPsr(AkfPsr&&) noexcept;
  AkfPsr& operator=(AkfPsr&&) noexcept;

  // One normalised measurement z_{k+1} in, the compensated normalised value out. Both throw
  // driftflow::Error when the filter's own output is not a number or lies beyond 1e15 (prior
  // half-ranges from its middle): it diverged, or the measurement was as far.
  double update(double z);
  // A missing measurement: predicts only (X+ = X-, P = P-) and stores the prediction, also as
  // the measurement history, so the lag structure of the phase space stays intact.
  double predict_only();

  int tau() const { return options_.tau; }
  int m() const { return options_.m; }
  int l() const { return options_.l; }
  int n_max() const { return options_.n_max; }
  double q() const { return options_.q; }  // the values in use (defaults resolved)
  double r() const { return options_.r; }
  double p0() const { return options_.p0; }
  // The measurement noise variance in use now: r, or the mean diagonal of the adapted R.
  double r_now() const;
  // adaptive: motion: the samples judged as motion so far (passed through), the number of
  // motion episodes, and whether the lane is moving now. Zero under the other rules.
  std::uint64_t motion_samples() const;
  std::uint64_t motion_episodes() const;
  bool moving() const;
  // The covariances in use now (copies, for diagnostics and tests).
  Eigen::MatrixXd measurement_covariance() const;
  Eigen::MatrixXd state_covariance() const;
  const AkfPsrOptions& options() const { return options_; }
  const RuleType& rule_type() const { return *rule_type_; }

  struct Impl;

 private:
  AkfPsrOptions options_;
  const RuleType* rule_type_ = nullptr;
  std::unique_ptr<AdaptiveRule> rule_;
  std::unique_ptr<Impl> impl_;  // none when the rule makes every output (rest_level)
};

}  // namespace driftflow

DRIFTFLOW_API_END
