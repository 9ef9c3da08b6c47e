// Adaptive rules as types registered by name (include/driftflow/adaptive_rule.hpp): the
// built-in ones, and the example rule of plugins/fixed_gain chosen from YAML.
#include <cmath>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <doctest/doctest.h>

#include <driftflow/adaptive_rule.hpp>
#include <driftflow/akf_psr.hpp>
#include <driftflow/compensator.hpp>
#include <driftflow/error.hpp>
#include <driftflow/metrics.hpp>
#include <driftflow/pipeline.hpp>
#include <driftflow/registry.hpp>

#include "support.hpp"

using namespace driftflow;

namespace {

// pipelines/fixed_gain.yaml run with the given settings into a folder of its own; returns the
// raw and compensated values of gx after the prior window.
struct Lane {
  std::vector<double> raw, comp;
};
// The example pipeline on its gx_lsb lane alone, the one the test reads: each lane's C-C fit is
// most of a run's time, and the test makes three runs.
Lane run_fixed_gain(const std::string& name, std::vector<std::string> set) {
  const std::string dir = test::temp_dir("rules-" + name);
  // Copied from a named string: g++ 12 at -O3 warns falsely (-Warray-bounds) on the
  // temporary a literal makes here, in some unity sources.
  static const std::string one_lane = "sources[0].columns=[gx_lsb]";
  set.push_back(one_lane);
  const PipelineSpec spec =
      load_pipeline(test::repo("pipelines/fixed_gain.yaml"), builtin_stages(), set, dir);
  const RunSummary s = run_pipeline(spec);
  REQUIRE(s.status == RunSummary::Status::complete);
  const std::string csv = dir + "/out/fixed-gain/mpu0.csv";
  Lane lane;
  lane.raw = test::read_column(csv, "gx_lsb");
  lane.comp = test::read_column(csv, "gx_lsb_comp");
  const auto prior = static_cast<std::ptrdiff_t>(spec.n_min);
  lane.raw.erase(lane.raw.begin(), lane.raw.begin() + prior);
  lane.comp.erase(lane.comp.begin(), lane.comp.begin() + prior);
  return lane;
}

double std_of(const std::vector<double>& x) {
  double mean = 0;
  for (double v : x) mean += v;
  mean /= static_cast<double>(x.size());
  double ss = 0;
  for (double v : x) ss += (v - mean) * (v - mean);
  return std::sqrt(ss / static_cast<double>(x.size() - 1));
}

std::string problems_of(const std::string& yaml_tail) {
  const std::string dir = test::temp_dir("rules-check");
  const std::string yaml = std::string("pipeline: p\nprior: 2000\nplugins: [\"") +
                           test::built::fixed_gain_plugin +
                           "\"]\n"
                           "sources: [{type: file, path: \"" +
                           test::kMpu +
                           "\", columns: [gx_lsb]}]\n"
                           "stages:\n  - {type: normalise}\n  - {type: neighbours, tau: 1, m: 2}\n"
                           "  - {type: akf, " +
                           yaml_tail + "}\nsinks: [{type: csv, path: out.csv}]\n";
  try {
    load_pipeline_text(yaml, dir + "/p.yaml", dir, builtin_stages());
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("rules: the built-in rules are registered by name, and an unknown one is refused") {
  for (const char* name : {"none", "sage_husa", "motion", "rest_level"}) {
    CAPTURE(name);
    const RuleType* t = find_rule(name);
    REQUIRE(t != nullptr);
    CHECK(t->origin == "built-in");
    CHECK(t->make);
  }
  // Only rest_level makes every output itself, and only the motion rules pass motion.
  CHECK_FALSE(find_rule("rest_level")->uses_model);
  CHECK(find_rule("none")->uses_model);
  CHECK(lets_motion_through(Adaptive::motion));
  CHECK_FALSE(lets_motion_through(Adaptive::sage_husa));
  // The 0.1.0 enum still names them.
  CHECK(RuleName(Adaptive::sage_husa) == RuleName("sage_husa"));
  CHECK_THROWS_WITH_AS(
      rule_type("sage_huza"),
      doctest::Contains("unknown adaptive rule 'sage_huza' (did you mean sage_husa?)"), Error);
  // The filter refuses it too, as the command line does.
  AkfPsrOptions o;
  o.adaptive = "fixed";
  std::vector<double> prior(600);
  test::Noise noise(3);
  for (double& v : prior) v = noise.normal();
  CHECK_THROWS_WITH_AS(AkfPsr(prior, o), doctest::Contains("unknown adaptive rule 'fixed'"), Error);
  const test::Run run = test::driftflow("filter " + test::kMpu + " --columns gx_lsb --output " +
                                        test::temp_dir("rules-cli") + "/o.csv --adaptive motoin");
  CHECK(run.status != 0);
  CHECK(run.err.find("--adaptive: unknown adaptive rule 'motoin' (did you mean motion?)") !=
        std::string::npos);
}

TEST_CASE("rules: rest_level makes every output itself and does not look at a neighbour model") {
  std::vector<double> prior(2000);
  test::Noise noise(11);
  for (double& v : prior) v = noise.normal();
  AkfPsrOptions o;
  o.tau = 1;
  o.m = 3;
  CHECK_FALSE(find_rule("rest_level")->uses_model);
  // A model of another dimension, empty: the paper's filter refuses it, rest_level does not
  // use it (and builds none of its own).
  auto wrong = [] { return make_neighbour_model(2, 1, 2000, 0, NeighbourSearch::kdtree); };
  o.adaptive = Adaptive::none;
  CHECK_THROWS_WITH_AS(AkfPsr(prior, o, wrong()), doctest::Contains("does not match the filter"),
                       Error);
  o.adaptive = Adaptive::rest_level;
  AkfPsr rest(prior, o, wrong());
  // Its output at rest is the prior's mean, whatever the Kalman step would have made of it.
  double mean = 0;
  for (double v : prior) mean += v / 2000;
  CHECK(rest.update(0.1) == doctest::Approx(mean).epsilon(1e-12));
}

TEST_CASE("rules: a plugin's rule from YAML, fixed_gain.constant, uses its gain") {
  // K = gain I. At gain 1 the update is X+ = Z: the output is the measurement itself.
  const Lane one = run_fixed_gain("one", {"stages[4].gain=1"});
  REQUIRE(one.raw.size() > 4000);
  double worst = 0;
  for (std::size_t i = 0; i < one.raw.size(); ++i)
    worst =
        std::max(worst, std::abs(one.comp[i] - one.raw[i]) / std::max(1.0, std::abs(one.raw[i])));
  CHECK(worst < 1e-9);
  // A smaller gain trusts the local model more: the output varies less, in order of the gain.
  const Lane low = run_fixed_gain("low", {"stages[4].gain=0.2"});
  const Lane high = run_fixed_gain("high", {"stages[4].gain=0.8"});
  const double raw = std_of(low.raw);
  const double r_low = std_of(low.comp) / raw, r_high = std_of(high.comp) / raw;
  CAPTURE(r_low);
  CAPTURE(r_high);
  CHECK(r_low < r_high);
  CHECK(r_high < 1.0);
  CHECK(r_low > 0.05);
}

TEST_CASE("rules: a plugin rule's parameter is checked, and refused with another rule") {
  CHECK(problems_of("adaptive: fixed_gain.constant, gain: 0.4") == "");
  CHECK(problems_of("adaptive: fixed_gain.constant, gain: 2")
            .find("gain: 2 is out of range: expected number in [0, 1]") != std::string::npos);
  CHECK(problems_of("adaptive: rest_level, gain: 0.4")
            .find("gain is a parameter of adaptive rule fixed_gain.constant, not of rest_level") !=
        std::string::npos);
  CHECK(
      problems_of("adaptive: fixed_gain.constnt")
          .find("unknown adaptive rule 'fixed_gain.constnt' (did you mean fixed_gain.constant?)") !=
      std::string::npos);
  // The rule is known in this program now, but a pipeline that does not load its plugin has not
  // its parameters: it is told to load it.
  const std::string dir = test::temp_dir("rules-unloaded");
  const std::string yaml =
      "pipeline: p\nprior: 2000\nsources: [{type: file, path: \"" + test::kMpu +
      "\", columns: [gx_lsb]}]\nstages:\n  - {type: normalise}\n"
      "  - {type: neighbours, tau: 1, m: 2}\n  - {type: akf, adaptive: fixed_gain.constant}\n"
      "sinks: [{type: csv, path: out.csv}]\n";
  CHECK_THROWS_WITH_AS(
      load_pipeline_text(yaml, dir + "/p.yaml", dir, builtin_stages()),
      doctest::Contains("which this pipeline does not load: name it under plugins:"), Error);
}

// A real walk (shipped) on which the local_linear transition diverges, as it can where the
// signal leaves the rest its library holds: the run stops at the filter's first output that is
// not a number or lies beyond any input (1e15 prior half-ranges), and names it; reading only
// the rows before it, every output is finite.
TEST_CASE("akf error: a filter that diverges stops at its first runaway output, named") {
  const std::string dir = test::temp_dir("rules-diverge");
  const std::string file = test::repo("pipelines/data/ngimu_short_walk_gyro.csv");
  const std::string args = "filter " + file +
                           " --columns gz_dps --n-min 2000 --adaptive none --transition "
                           "local_linear --clip-apply stream --quiet --output " +
                           dir + "/o.csv";
  const test::Run r = test::driftflow(args);
  CHECK(r.status == 2);
  CAPTURE(r.err);
  CHECK(r.err.find("lane ngimu_short_walk_gyro.gz_dps: stage akf: the filter's output is ") !=
        std::string::npos);
  CHECK(r.err.find(": it diverged (its stored outputs feed its predictions)") != std::string::npos);
  CHECK(r.err.find("try transition: paper") != std::string::npos);
  const auto at = r.err.find("(sample ");
  REQUIRE(at != std::string::npos);
  const long sample = std::stol(r.err.substr(at + 8));
  CHECK(sample >= 2000);  // after the prior window
  CHECK(r.err.find("(sample " + std::to_string(sample) + ", line " + std::to_string(sample + 2) +
                   ")") != std::string::npos);
  // The filter is causal: the rows before that sample alone give those outputs, all finite.
  const test::Run before = test::driftflow(args + " --max-rows " + std::to_string(sample));
  REQUIRE_MESSAGE(before.status == 0, before.err);
  const std::vector<double> out = test::read_column(dir + "/o.csv", "gz_dps_comp");
  CHECK(out.size() == static_cast<std::size_t>(sample));
  for (double v : out) REQUIRE(std::isfinite(v));

  // The Compensator with the same settings throws at the same sample, and every later push too.
  CompensatorOptions o;
  o.n_min = 2000;
  set_option(o, "adaptive", std::string("none"));
  set_option(o, "transition", std::string("local_linear"));
  set_option(o, "clip_apply", std::string("stream"));
  Compensator c(o);
  const std::vector<double> x = test::read_column(file, "gz_dps");
  long thrown = -1;
  for (std::size_t i = 0; i < x.size() && thrown < 0; ++i) {
    try {
      c.push(x[i]);
    } catch (const Error& e) {
      thrown = static_cast<long>(i);
      CHECK(e.sample().value_or(0) == i);
      CHECK(std::string(e.what()).find("it diverged") != std::string::npos);
    }
  }
  CHECK(thrown == sample);
  CHECK_THROWS_WITH_AS(c.push(x[0]), doctest::Contains("it diverged"), Error);
}

// The outputs of `driftflow filter` on the shipped MPU-6050 for each case of a file of sha256
// made with another revision's tool (the file says how); returns the cases compared.
namespace {
[[maybe_unused]] int compare_with_hashes(const std::string& hashes) {
  const std::string dir = test::temp_dir("rules-hashes");
  int cases = 0;
  for (const std::string& line : test::lines_of(test::read_file(test::repo(hashes)))) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    std::string adaptive, transition, clip, sha;
    in >> adaptive >> transition >> clip >> sha;
    CAPTURE(line);
    const test::Run run = test::driftflow(
        "filter " + test::kMpu + " --columns gx_lsb,gy_lsb,gz_lsb --n-min 2000 --quiet --output " +
        dir + "/o.csv" + " --adaptive " + adaptive + " --transition " + transition +
        " --clip-apply " + clip + " && sha256sum < " + dir + "/o.csv");
    REQUIRE(run.status == 0);
    CHECK(run.out.substr(0, 64) == sha);
    ++cases;
  }
  return cases;
}
}  // namespace

// The bits are those of GCC's release build, the one CI tests the tool in.
#if defined(DRIFTFLOW_SANITIZED) || defined(__clang__) || !defined(NDEBUG)
#define DRIFTFLOW_SKIP_BITS 1
#endif

TEST_CASE("rules: none and sage_husa give 0.1.0's outputs, bit for bit") {
  // Against release 0.1.0's own tool; scripts/same-outputs.sh compares the outputs themselves,
  // on the ADIS16405 too.
#ifdef DRIFTFLOW_SKIP_BITS
  std::cout << "SKIPPED: outputs are compared bit for bit in GCC's release build\n";
#else
  CHECK(compare_with_hashes("tests/data/outputs-0.1.0.sha256") == 5);
#endif
}

TEST_CASE("rules: motion and rest_level give the outputs they had before the rules were classes") {
  // Against the tool of dc8e275; `scripts/same-outputs.sh dc8e275 motion rest_level` compares
  // the outputs themselves.
#ifdef DRIFTFLOW_SKIP_BITS
  std::cout << "SKIPPED: outputs are compared bit for bit in GCC's release build\n";
#else
  CHECK(compare_with_hashes("tests/data/outputs-dc8e275.sha256") == 4);
#endif
}
