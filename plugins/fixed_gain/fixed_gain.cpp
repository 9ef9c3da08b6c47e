// The fixed_gain plugin: an adaptive rule, `fixed_gain.constant`, that replaces the Kalman gain
// K = P- (P- + R)^-1 (eq. 24) by K = gain I. It is the steady state of a Kalman filter whose
// Q and R never change, taken as a number the user sets (an alpha filter on the phase space):
// gain 1 outputs the measurement, smaller gains trust the local model more. It is the smallest
// complete example of a rule (include/driftflow/adaptive_rule.hpp): a parameter declared once,
// a class that owns its state, and a registration by name.
//
//   stages:
//     - {type: akf, adaptive: fixed_gain.constant, gain: 0.3}
//
// Threading and lifetime: one rule per lane, called from its lane's thread (adaptive_rule.hpp).
#include <memory>

#include <driftflow/adaptive_rule.hpp>
#include <driftflow/plugin.hpp>

namespace {

constexpr driftflow::ParamSpec gain{
    .name = "gain",
    .type = driftflow::ParamType::real,
    .min = 0,
    .max = 1,
    .default_value = 0.5,
    .doc = "fixed_gain.constant: the Kalman gain K = gain I, in place of P- (P- + R)^-1"};

class ConstantGain final : public driftflow::AdaptiveRule {
 public:
  explicit ConstantGain(double g) : gain_(g) {}
  bool gain(MatrixRef K, ConstMatrixRef, ConstMatrixRef) override {
    K.setIdentity();
    K *= gain_;
    return true;
  }

 private:
  double gain_;
};

void register_rules(driftflow::PluginRegistrar& r) {
  driftflow::RuleType t;
  t.name = "fixed_gain.constant";
  t.summary = "the Kalman gain fixed at gain I (an alpha filter on the phase space)";
  t.params = {&gain};
  t.make = [](const driftflow::RuleContext& c) -> std::unique_ptr<driftflow::AdaptiveRule> {
    return std::make_unique<ConstantGain>(c.values.number(gain));
  };
  r.add_rule(std::move(t));
}

}  // namespace

DRIFTFLOW_PLUGIN("fixed_gain", FIXED_GAIN_VERSION,
                 "an adaptive rule that fixes the Kalman gain (fixed_gain.constant)",
                 register_rules)
