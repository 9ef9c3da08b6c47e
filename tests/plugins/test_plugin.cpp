// Plugins for the loader's tests, one source built several times: TEST_PLUGIN_NAME names the
// plugin; every one registers `test.same` (so two of them clash) and `test.throws_<name>`, a
// stage that throws at a given sample.
#include <memory>
#include <stdexcept>
#include <string>

#include <driftflow/plugin.hpp>

namespace {

inline constexpr std::string_view kinds[] = {"error", "std", "other"};
inline constexpr driftflow::ParamSpec at{.name = "at",
                                         .type = driftflow::ParamType::integer,
                                         .unit = "samples",
                                         .min = 0,
                                         .max = 1e9,
                                         .default_value = 3000,
                                         .doc = "the sample that throws"};
inline constexpr driftflow::ParamSpec kind{
    .name = "kind",
    .type = driftflow::ParamType::choice,
    .default_value = 0,
    .choices = kinds,
    .doc =
        "what is thrown: driftflow::Error, std::runtime_error, "
        "or an int"};
inline constexpr driftflow::ParamSpec above{.name = "above",
                                            .type = driftflow::ParamType::real,
                                            .min = -1e300,
                                            .max = 1e300,
                                            .default_value = -1e300,
                                            .doc =
                                                "throws only where the sample's raw value is above "
                                                "this: on one lane of several"};
inline constexpr const driftflow::ParamSpec* params[] = {&at, &kind, &above};

class Throws final : public driftflow::LaneStage {
 public:
  explicit Throws(const driftflow::ParamValues& v)
      : at_(static_cast<std::uint64_t>(v.integer(at))),
        kind_(v.choice(kind)),
        above_(v.number(above)) {}
  void fit(driftflow::LaneModel&) override {}
  void process(std::span<driftflow::Sample> samples, std::uint64_t first) override {
    for (std::size_t i = 0; i < samples.size(); ++i) {
      if (first + i != at_ || !(samples[i].raw > above_)) continue;
      if (kind_ == 0) throw driftflow::Error("the test stage gives up", first + i);
      if (kind_ == 1) throw std::runtime_error("the test stage ran out of something");
      throw 42;
    }
  }

 private:
  std::uint64_t at_;
  int kind_;
  double above_;
};

class PassThrough final : public driftflow::LaneStage {
 public:
  void fit(driftflow::LaneModel&) override {}
  void process(std::span<driftflow::Sample>, std::uint64_t) override {}
};

void register_stages(driftflow::PluginRegistrar& r) {
#if defined(TEST_PLUGIN_NO_FACTORY)
  // A lane type without its factory: refused when it registers.
  driftflow::StageType bad;
  bad.name = "test.no_factory";
  bad.summary = "has no make_lane";
  r.add(bad);
#elif defined(TEST_PLUGIN_NULL_FACTORY)
  // A factory that makes nothing: refused when the run makes its stages.
  driftflow::StageType bad;
  bad.name = "test.null_factory";
  bad.summary = "makes a null stage";
  bad.make_lane = [](const driftflow::ParamValues&) -> std::unique_ptr<driftflow::LaneStage> {
    return nullptr;
  };
  r.add(bad);
  return;
#endif
  driftflow::StageType same;
  same.name = "test.same";
  same.summary = "passes samples through";
  same.make_lane = [](const driftflow::ParamValues&) { return std::make_unique<PassThrough>(); };
  r.add(same);
  driftflow::StageType t;
  t.name = std::string("test.throws_") + TEST_PLUGIN_NAME;
  t.summary = "throws at one sample";
  t.params.assign(std::begin(params), std::end(params));
  t.make_lane = [](const driftflow::ParamValues& v) { return std::make_unique<Throws>(v); };
  r.add(t);
}

}  // namespace

DRIFTFLOW_PLUGIN(TEST_PLUGIN_NAME, "1.0.0", "a plugin for the loader's tests", register_stages)
