// What adding a source type takes: this file alone, and one registration line (registry.add
// below). The source is a simulated gyro axis, a sine plus deterministic noise, made in memory;
// a pipeline declares it in YAML like a built-in one, with its parameters checked from their
// declarations, and its lanes go through the same stages and sinks (docs/DESIGN.md, "Where a
// new part goes").
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include <driftflow/compensator.hpp>
#include <driftflow/params.hpp>
#include <driftflow/pipeline.hpp>
#include <driftflow/registry.hpp>

#include "support.hpp"

using namespace driftflow;

namespace {

namespace sine_params {
inline constexpr ParamSpec rows{.name = "rows",
                                .type = ParamType::integer,
                                .min = 1,
                                .max = 1e7,
                                .default_value = 3000,
                                .doc = "rows to make"};
inline constexpr ParamSpec amplitude{.name = "amplitude",
                                     .type = ParamType::real,
                                     .unit = "deg/s",
                                     .min = 0,
                                     .max = 1e3,
                                     .default_value = 1,
                                     .doc = "of the sine"};
inline constexpr const ParamSpec* all[] = {&rows, &amplitude};
}  // namespace sine_params

// Row i of the simulated axis: a sine of period 500 samples plus a fixed pseudo-random part.
double sine_value(std::uint64_t i, double amplitude) {
  const double noise = std::fmod(static_cast<double>(i * 7919 % 1009), 17.0) / 17.0 - 0.5;
  return amplitude * std::sin(2 * M_PI * static_cast<double>(i) / 500.0) + 0.1 * noise;
}

class SineSource final : public Source {
 public:
  SineSource(std::uint64_t rows, double amplitude, std::size_t chunk_rows)
      : rows_(rows), amplitude_(amplitude), chunk_rows_(chunk_rows) {}
  const std::string& device() const override { return device_; }
  const std::vector<std::string>& columns() const override { return columns_; }
  const std::string& header_text() const override { return header_; }
  std::string where() const override { return "sine"; }
  double sample_period() const override { return 0.01; }
  SourceFaults faults() const override {
    SourceFaults f;
    f.lanes.resize(1);
    return f;
  }
  bool next(Chunk& chunk) override {
    if (next_ == rows_) return false;
    chunk.lanes.resize(1);
    for (std::size_t k = 0; k < chunk_rows_ && next_ < rows_; ++k, ++next_) {
      const double v = sine_value(next_, amplitude_);
      chunk.lines.push_back(std::to_string(next_));
      chunk.line_numbers.push_back(0);
      chunk.lanes[0].push_back(Sample{.raw = v, .value = v, .flags = 0});
    }
    return true;
  }

 private:
  std::uint64_t rows_, next_ = 0;
  double amplitude_;
  std::size_t chunk_rows_;
  std::string device_ = "sim", header_ = "row";
  std::vector<std::string> columns_ = {"gx"};
};

StageType sine_source_type() {
  StageType t;
  t.kind = StageKind::source;
  t.name = "sine";
  t.summary = "a simulated gyro axis: a sine plus fixed noise";
  t.params.assign(std::begin(sine_params::all), std::end(sine_params::all));
  t.make_source = [](const ParamValues& v, const SourceContext& c) {
    return std::make_unique<SineSource>(static_cast<std::uint64_t>(v.integer(sine_params::rows)),
                                        v.number(sine_params::amplitude), c.chunk_rows);
  };
  return t;
}

}  // namespace

TEST_CASE("new source: one file and one registration line, run from YAML like a built-in") {
  Registry registry = builtin_registry();
  registry.add(sine_source_type());  // the registration line
  const std::string dir = test::temp_dir("new-source");
  const PipelineSpec spec = load_pipeline_text(R"(
pipeline: simulated
prior: 1000
chunk_rows: 256
sources: [{type: sine, rows: 3000, amplitude: 2}]
stages: [{type: ar1_kf}]
sinks: [{type: csv, path: out.csv}]
)",
                                               dir + "/p.yaml", dir, registry);
  const RunSummary s = run_pipeline(spec);
  REQUIRE(s.status == RunSummary::Status::complete);
  // Its lane went through the stage as any other: the Compensator's outputs, bit for bit.
  CompensatorOptions o;
  o.method = Method::ar1_kf;
  o.n_min = 1000;
  Compensator c(o);
  const auto out = test::read_column(dir + "/out.csv", "gx_comp");
  REQUIRE(out.size() == 3000);
  for (std::uint64_t i = 0; i < 3000; ++i) REQUIRE(out[i] == c.push(sine_value(i, 2)));
}

TEST_CASE("new source error: its parameters are checked from their declarations") {
  Registry registry = builtin_registry();
  registry.add(sine_source_type());
  const std::string dir = test::temp_dir("new-source-bad");
  CHECK_THROWS_WITH_AS(load_pipeline_text(R"(
pipeline: simulated
prior: 1000
sources: [{type: sine, rows: 3000, amplitud: 2}]
stages: [{type: ar1_kf}]
sinks: [{type: csv, path: out.csv}]
)",
                                          dir + "/p.yaml", dir, registry),
                       doctest::Contains("sources[0].amplitud: unknown key 'amplitud'; did you "
                                         "mean 'amplitude'?"),
                       PipelineError);
}
