// A whole plugin in one file: the lane stage `example.bias` removes the mean of the prior
// window (the turn-on bias of a gyro at rest) from every later sample.
#include <driftflow/plugin.hpp>

namespace {

// Each parameter is declared once; YAML validation and `driftflow stages` read it from here.
constexpr driftflow::ParamSpec scale{.name = "scale",
                                     .type = driftflow::ParamType::real,
                                     .min = 0,
                                     .max = 1e6,
                                     .default_value = 1,
                                     .doc = "multiplies the bias removed"};
constexpr const driftflow::ParamSpec* params[] = {&scale};

class Bias final : public driftflow::LaneStage {
 public:
  explicit Bias(double scale) : scale_(scale) {}
  void fit(driftflow::LaneModel& model) override {  // once, on the prior window
    double sum = 0;
    for (double x : model.prior) sum += x;
    bias_ = scale_ * sum / static_cast<double>(model.prior.size());
    for (double& x : model.prior) x -= bias_;  // what later stages fit on
    model.figures["bias"] = bias_;             // reported in report.json
  }
  void process(std::span<driftflow::Sample> samples, std::uint64_t) override {
    for (driftflow::Sample& s : samples) s.value -= bias_;
  }

 private:
  double scale_, bias_ = 0;
};

void register_stages(driftflow::PluginRegistrar& r) {
  driftflow::StageType t;
  t.name = "example.bias";
  t.summary = "removes the prior window's mean from every sample";
  t.params.assign(std::begin(params), std::end(params));
  t.make_lane = [](const driftflow::ParamValues& v) {
    return std::make_unique<Bias>(v.number(scale));
  };
  r.add(std::move(t));
}

}  // namespace

DRIFTFLOW_PLUGIN("example", "1.0.0", "bias removal, the smallest useful plugin", register_stages)
