// Adaptive rules: what the AKF-PSR filter of one lane does with each measurement besides the
// paper's Kalman update (eqs. 23-27). A rule is a class that owns its state and parameters; the
// filter calls it at four points of every step, and a rule registered by name is chosen with the
// akf stage's `adaptive:` (docs/MOTION.md, "Adaptive rules"). Built in:
//   none        fixed Q and R: the paper;
//   sage_husa   a fading-memory estimate of R from the innovations (adapt);
//   motion      the rest model judges each sample; what it cannot explain passes (measure);
//   rest_level  the rest level at rest, every detected rotation passed with the drift removed;
//               it makes every output itself, so the filter builds no neighbour model for it.
// A plugin adds one with PluginRegistrar::add_rule (plugins/fixed_gain is an example); its own
// parameters are then parameters of the akf stage, valid when the rule is chosen.
//
// One step k -> k+1 of the filter, with the calls to its rule:
//   X-, P- = A P A^T + Q                        (prediction, eqs. 21-23)
//   v = measure(z, {X-_m, P-_mm + R_mm})        restart: P = P_0, P- again; v.y (default z)
//                                               joins the history; pass: output v.out, the
//                                               store, P and R unchanged
//   nu = Z - X-; adapt(R, nu, P-)               (may change R)
//   K = gain(P-, R) or P- (P- + R)^-1           (eq. 24)
//   X+ = X- + K nu, P = (I - K) P-              (eqs. 25, 27)
//   output = output(X+_m, true)                 (X+_m is stored as the next a-priori value)
// and for a missing sample: v = missing(); pass, or P = P-, output(X-_m, false).
// Every value is in the lane's normalised units. Matrices are m x m, m the embedding dimension.
//
// Threading: a rule belongs to one lane's filter and is called from one thread at a time. The
// table of rule types is filled and read under a lock, from any thread. Lifetime: a rule lives
// as long as its filter; a RuleType lives until the program ends (a plugin is never unloaded).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include <driftflow/export.h>
#include <driftflow/params.hpp>

DRIFTFLOW_API_BEGIN

namespace driftflow {

struct AkfPsrOptions;

// The filter's forecast of the newest component, when a measurement arrives.
struct Prediction {
  double x = 0;  // X-_m, the predicted value
  double s = 0;  // P-_mm + R_mm, the variance of its innovation
};

// What the filter does with a measurement (or a missing sample).
struct Verdict {
  // The measurement in the filter's coordinates, kept in its history (the lags of the phase
  // vector); unset: the measurement itself (for a missing sample, the prediction).
  std::optional<double> y = std::nullopt;
  bool pass = false;     // output `out`; the store, P and R stay as they are
  double out = 0;        // when pass: the output
  bool restart = false;  // P = P_0 before the update: the state estimate is stale
};

class AdaptiveRule {
 public:
  using MatrixRef = Eigen::Ref<Eigen::MatrixXd>;
  using ConstMatrixRef = const Eigen::Ref<const Eigen::MatrixXd>&;
  using ConstVectorRef = const Eigen::Ref<const Eigen::VectorXd>&;

  virtual ~AdaptiveRule() = default;
  // A measurement z arrives. The default: the Kalman update with z.
  virtual Verdict measure(double /*z*/, const Prediction&) { return {}; }
  // A sample is missing. The default: predict only (pass = false; y is not used).
  virtual Verdict missing() { return {}; }
  // Before the gain: may change R in place, from the innovation nu and P-.
  virtual void adapt(MatrixRef /*R*/, ConstVectorRef /*nu*/, ConstMatrixRef /*P_pred*/) {}
  // May set the gain K itself and return true; false keeps K = P- (P- + R)^-1 (eq. 24).
  virtual bool gain(MatrixRef /*K*/, ConstMatrixRef /*P_pred*/, ConstMatrixRef /*R*/) {
    return false;
  }
  // The lane's output from the filter's newest component: after an update (measured) or a
  // prediction only.
  virtual double output(double x, bool /*measured*/) { return x; }
  // For the report: the samples judged as motion, their episodes, and whether it moves now.
  virtual std::uint64_t motion_samples() const { return 0; }
  virtual std::uint64_t motion_episodes() const { return 0; }
  virtual bool moving() const { return false; }
};

// What a rule is made from: the lane's prior and the filter's options, resolved.
struct RuleContext {
  std::span<const double> prior;  // the clipped, normalised prior window
  const AkfPsrOptions& options;   // q, r, p0, n_max, ... as the filter uses them
  double phi = 0;                 // the prior's AR(1) coefficient
  // The akf stage's parameter values, the rule's own among them (its defaults when the filter
  // is made without a stage).
  const ParamValues& values;
};

struct RuleType {
  std::string name;     // as written after `adaptive:`; a plugin's holds a dot
  std::string summary;  // one line
  // Its own parameters (a plugin's), accepted on the akf stage when the rule is chosen. Built-in
  // rules read theirs from AkfPsrOptions (b, r_bound, motion_gate, rest_hold, min_rate).
  std::vector<const ParamSpec*> params;
  std::string origin = "built-in";   // or the plugin's "plugin NAME VERSION, PATH"
  bool lets_motion_through = false;  // cannot run behind a stream clip
  bool uses_model = true;  // false: it makes every output; no neighbour model, no Kalman step
  // Throws driftflow::Error for bad options.
  std::function<std::unique_ptr<AdaptiveRule>(const RuleContext&)> make;
};

// The rule types: the built-in ones and those plugins added.
const RuleType* find_rule(std::string_view name);
std::vector<const RuleType*> rule_types();  // by name
// The rule of this name, or driftflow::Error naming the known ones and the nearest.
const RuleType& rule_type(std::string_view name);
// The rule that declares `p` as its own (a plugin rule's parameter on the akf stage), or null.
const RuleType* rule_declaring(const ParamSpec& p);
// Adds a type; the same name from the same origin again adds nothing. Throws driftflow::Error
// for an empty name, no factory, or a name taken by another origin.
void add_rule(RuleType type);

}  // namespace driftflow

DRIFTFLOW_API_END
