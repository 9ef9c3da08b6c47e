// adaptive: motion, the default: motion passes through, rest is compensated, the store keeps
// rest only; and the harness targets on real resting noise with known motion added
// (analysis/motion_eval.hpp, docs/MOTION.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <driftflow/akf_psr.hpp>
#include <driftflow/compensator.hpp>
#include <driftflow/error.hpp>
#include <driftflow/metrics.hpp>
#include <driftflow/pipeline.hpp>
#include <driftflow/registry.hpp>

#include "analysis/motion_eval.hpp"
#include "support.hpp"

using namespace driftflow;

namespace {

// White noise of std 0.1 in normalised units, as a resting gyro's after the normaliser.
std::vector<double> rest_noise(std::size_t n, std::uint64_t seed) {
  test::Noise noise(seed);
  std::vector<double> x(n);
  for (double& v : x) v = 0.1 * noise.normal();
  return x;
}

AkfPsrOptions motion_options() {
  AkfPsrOptions o;
  o.tau = 2;
  o.m = 2;
  o.adaptive = Adaptive::motion;
  return o;
}

std::vector<double> mpu_gx_dps() {
  auto x = test::read_column(test::kMpu, "gx_lsb");
  for (double& v : x) v /= 131;  // LSB per deg/s
  return x;
}

}  // namespace

TEST_CASE("motion: the default everywhere, the paper's experiment names none") {
  const CompensatorOptions compensator;
  const AkfPsrOptions filter;
  CHECK(compensator.adaptive == Adaptive::rest_level);
  CHECK(filter.adaptive == Adaptive::rest_level);
  // The reproduction settings keep the paper's fixed filter.
  const PipelineSpec spec =
      load_pipeline(test::repo("pipelines/mpu6050_paper.yaml"), builtin_stages());
  const StageConfig& akf = spec.stages.back();
  REQUIRE(akf.type->name == "akf");
  CHECK(akf.values.text(akf_params::adaptive) == "none");
  CHECK(test::read_file(test::repo("scripts/demo.sh")).find("--adaptive none") !=
        std::string::npos);
}

TEST_CASE("motion: a sample far off the rest level passes through unchanged and is counted") {
  const std::vector<double> prior = rest_noise(1000, 1);
  AkfPsr f(prior, motion_options());
  const std::vector<double> rest = rest_noise(200, 2);
  for (double z : rest) f.update(z);
  const std::uint64_t before = f.motion_samples();
  // A turn: 30 samples at 50 sigma.
  for (int i = 0; i < 30; ++i) CHECK(f.update(5.0 + 0.01 * i) == 5.0 + 0.01 * i);
  CHECK(f.moving());
  CHECK(f.motion_samples() == before + 30);
  CHECK(f.motion_episodes() >= 1);
}

TEST_CASE("motion: compensation resumes after rest_hold samples at the rest level") {
  const std::vector<double> prior = rest_noise(1000, 3);
  AkfPsrOptions o = motion_options();
  o.rest_hold = 10;
  AkfPsr f(prior, o);
  for (int i = 0; i < 50; ++i) f.update(5.0);  // moving
  REQUIRE(f.moving());
  const std::vector<double> rest = rest_noise(40, 4);
  // The first rest_hold samples at rest still pass through (the lane is not yet judged still).
  for (int i = 0; i < 9; ++i)
    CHECK(f.update(rest[static_cast<std::size_t>(i)]) == rest[static_cast<std::size_t>(i)]);
  CHECK(f.moving());
  // The tenth ends the motion, and it and the rest are filtered again: not the raw values.
  int filtered = 0;
  for (int i = 9; i < 40; ++i)
    filtered += f.update(rest[static_cast<std::size_t>(i)]) != rest[static_cast<std::size_t>(i)];
  CHECK_FALSE(f.moving());
  CHECK(filtered == 31);
}

TEST_CASE("motion: a motion longer than the store leaves rest compensation as it was") {
  // n_max = the prior's 1000 values. Had the 3000 motion samples entered the store, the
  // library would hold nothing of rest right after the motion, and its predictions would be
  // those of the motion. They do not enter it: right after the motion, the output at rest is as
  // much smaller than the raw noise as before.
  const std::vector<double> prior = rest_noise(1000, 5);
  AkfPsr a(prior, motion_options()), b(prior, motion_options());
  for (int i = 0; i < 3000; ++i) b.update(3.0 + std::sin(i * 0.2));  // never steady
  REQUIRE(b.motion_samples() == 3000);
  const std::vector<double> rest = rest_noise(2000, 6);
  std::vector<double> out_a, out_b, in;
  for (std::size_t i = 0; i < rest.size(); ++i) {
    const double ya = a.update(rest[i]), yb = b.update(rest[i]);
    if (i < 10 || i >= 210) continue;  // the 200 samples after rest_hold
    in.push_back(rest[i]);
    out_a.push_back(ya);
    out_b.push_back(yb);
  }
  const double ratio_a = sample_std(out_a) / sample_std(in);
  const double ratio_b = sample_std(out_b) / sample_std(in);
  CAPTURE(ratio_a);
  CAPTURE(ratio_b);
  CHECK(ratio_a < 0.8);  // the filter compensates white noise at all
  CHECK(std::abs(ratio_b - ratio_a) < 0.02);
  CHECK(std::abs(mean(out_b) - mean(out_a)) < 0.01);  // and around the same level
}

TEST_CASE("motion: a bias that moved during a motion becomes the rest level again") {
  // Rest at 0, a motion, then rest at 0.6: 6 sigma off the old level, so the level test alone
  // would keep the lane moving for ever. A steady window (a tenth of the prior, 100 samples)
  // at the new level makes it the rest level, and compensation resumes around it.
  const std::vector<double> prior = rest_noise(1000, 11);
  AkfPsr f(prior, motion_options());
  for (int i = 0; i < 100; ++i) f.update(5.0 + std::sin(i * 0.3));
  REQUIRE(f.moving());
  const std::vector<double> rest = rest_noise(1000, 12);
  std::vector<double> in, out;
  for (std::size_t i = 0; i < rest.size(); ++i) {
    const double y = f.update(0.6 + rest[i]);
    if (i >= 300) {
      in.push_back(0.6 + rest[i]);
      out.push_back(y);
    }
  }
  CHECK_FALSE(f.moving());
  CHECK(f.motion_samples() < 100 + 200);                   // rested again within 200 samples
  CHECK(sample_std(out) < 0.8 * sample_std(in));           // compensated
  CHECK(mean(out) == doctest::Approx(0.6).epsilon(0.05));  // around the new level
}

TEST_CASE("motion: a long phase vector is free of motion before compensation resumes") {
  // tau 10, m 3: a phase vector spans 21 samples, more than rest_hold (10). Resuming before
  // they are all at rest would feed motion into the first update (a spike stored for good).
  AkfPsrOptions o = motion_options();
  o.tau = 10;
  o.m = 3;
  const std::vector<double> prior = rest_noise(2000, 13);
  AkfPsr f(prior, o);
  for (int i = 0; i < 200; ++i) f.update(50.0);
  const std::vector<double> rest = rest_noise(1500, 14);
  double worst = 0;
  std::uint64_t episodes_after = 0;
  const std::uint64_t episodes = f.motion_episodes();
  for (double z : rest) worst = std::max(worst, std::abs(f.update(z)));
  episodes_after = f.motion_episodes() - episodes;
  CHECK(worst < 0.6);  // within 6 sigma of rest: no output of the motion
  CHECK(episodes_after <= 1);
  CHECK_FALSE(f.moving());
}

TEST_CASE("motion: a missing sample while moving leaves the store and P alone") {
  const std::vector<double> prior = rest_noise(1000, 15);
  AkfPsr a(prior, motion_options()), b(prior, motion_options());
  for (AkfPsr* f : {&a, &b}) {
    for (int i = 0; i < 50; ++i) f->update(5.0 + 0.3 * std::sin(i * 0.7));
  }
  const Eigen::MatrixXd P = b.state_covariance();
  b.predict_only();  // a gap in the middle of the motion
  CHECK(b.state_covariance() == P);
  CHECK(b.moving());
  // Both rest again on the same samples; with the gap stored nowhere, their outputs agree
  // once the measurement histories are the same again.
  const std::vector<double> rest = rest_noise(400, 16);
  double worst = 0;
  for (std::size_t i = 0; i < rest.size(); ++i) {
    const double ya = a.update(rest[i]), yb = b.update(rest[i]);
    if (i >= 20) worst = std::max(worst, std::abs(ya - yb));
  }
  CHECK(worst < 1e-12);
}

TEST_CASE("motion error: the stream clip would cap motion, so the pair is refused") {
  CompensatorOptions o;
  o.adaptive = Adaptive::motion;
  o.clip_apply = ClipApply::stream;
  CHECK_THROWS_WITH_AS(Compensator{o},
                       doctest::Contains("adaptive = motion lets motion through, but clip_apply "
                                         "= stream caps every sample"),
                       Error);
  o.adaptive = Adaptive::none;  // the paper's experiment
  CHECK_NOTHROW(Compensator{o});
}

TEST_CASE("motion: turns on the shipped MPU-6050's resting noise meet the targets") {
  // Targets (docs/MOTION.md): each turn's integrated angle within 1%, the rest std at most 0.6
  // of the raw one. RMSE and recovery are held to what docs/MOTION.md states: at most 5% above
  // the raw RMSE during motion, back to rest within 2 s.
  const std::vector<double> x = mpu_gx_dps();
  // The defaults, the C-C method run once for the twelve runs (bit for bit the same outputs:
  // "motion: with_phase_space fits once what each run would fit").
  const CompensatorOptions o = motion::with_phase_space(x, {});
  const auto scenarios = motion::standard_scenarios(100, x.size() - 5000);
  REQUIRE(scenarios.size() == 12);
  for (const motion::Scenario& s : scenarios) {
    const motion::Result r = motion::evaluate(s, x, o, 100);
    CAPTURE(s.name);
    CHECK(r.angle_error_pct <= 1.0);
    CHECK(r.rest_ratio <= 0.6);
    CHECK(r.rmse_comp <= 1.05 * r.rmse_raw);
    CHECK(r.recovery_s <= 2.0);
    CHECK(r.peak_ratio == doctest::Approx(1).epsilon(0.02));  // no shrinkage of the peaks
    CHECK(r.motion_samples > 0);
  }
}

TEST_CASE(
    "motion: the paper's fixed filter fails the same harness, which is why it is not the default") {
  // The contrast that motivates the rule: with the stream clip (the paper's experiment) a
  // 90-degree turn integrates to a few degrees; without it the RMSE during fast motion is many
  // times the raw one.
  const std::vector<double> x = mpu_gx_dps();
  CompensatorOptions paper;
  paper.adaptive = Adaptive::none;
  // One C-C fit for both: the stream clip leaves the prior window as it is.
  paper = motion::with_phase_space(x, paper);
  CompensatorOptions clip = paper;
  clip.clip_apply = ClipApply::stream;
  const auto scenarios = motion::standard_scenarios(100, x.size() - 5000);
  const motion::Scenario& fast = scenarios[3];  // peak 100 deg/s
  REQUIRE(fast.name == "turn 90 deg, peak 100 deg/s");
  CHECK(motion::evaluate(fast, x, clip, 100).angle_error_pct > 90);
  const motion::Result p = motion::evaluate(fast, x, paper, 100);
  CHECK(p.rmse_comp > 5 * p.rmse_raw);
}

TEST_CASE("motion: the ADIS16405 recording's resting noise meets the targets too") {
  if (!test::need_shared("the ADIS16405 recording (its licence forbids shipping it)")) return;
  const std::vector<double> x = test::read_column(
      *test::shared_dir() + "/data/adis16405_smac_imudata/adis16405_imu1_static_first320000.csv",
      "gx_dps", 40000);
  const CompensatorOptions o = motion::with_phase_space(x, {});  // the defaults, fitted once
  for (const motion::Scenario& s : motion::standard_scenarios(100, x.size() - 5000)) {
    const motion::Result r = motion::evaluate(s, x, o, 100);
    CAPTURE(s.name);
    CHECK(r.angle_error_pct <= 1.0);
    CHECK(r.rest_ratio <= 0.6);
    CHECK(r.rmse_comp <= 1.05 * r.rmse_raw);
    CHECK(r.recovery_s <= 2.0);
  }
}

TEST_CASE("motion: the report counts the samples judged as motion per lane") {
  const std::string dir = test::temp_dir("motion-report");
  // The shipped recording's gx with a 30 deg/s step (3930 LSB) for rows 7000..7299.
  const auto cols = test::read_csv(test::kMpu);
  std::string csv = "t_s,gx,gy\n";
  for (std::size_t k = 0; k < cols[0].size(); ++k) {
    const double step = k >= 7000 && k < 7300 ? 3930 : 0;
    csv += std::to_string(cols[0][k]) + "," + std::to_string(cols[1][k] + step) + "," +
           std::to_string(cols[2][k]) + "\n";
  }
  test::write_file(dir + "/d.csv", csv);
  test::write_file(dir + "/p.yaml",
                   "pipeline: m\nsources: [{type: file, path: d.csv, device: imu}]\n"
                   "stages: [{type: outlier_clip}, {type: normalise}, {type: neighbours, tau: 2, "
                   "m: 2}, {type: akf}]\nsinks: [{type: csv, path: o.csv}, {type: report, path: "
                   "r, svg: \"\"}]\n");
  const test::Run r = test::driftflow("run '" + dir + "/p.yaml' --quiet");
  REQUIRE_MESSAGE(r.status == 0, r.err);
  std::ifstream f(dir + "/r/report.json");
  const nlohmann::json j = nlohmann::json::parse(f);
  const auto gx = j["lanes"]["imu.gx"]["motion_samples"].get<long long>();
  // The step, then the window of 144 samples the default rule (rest_level) waits at the rest
  // level before it rests again, and a few samples at most for false alarms.
  CHECK(gx >= 300);
  CHECK(gx <= 300 + 144 + 20);
  CHECK(j["lanes"]["imu.gy"]["motion_samples"].get<long long>() <= 20);
  // The step passed through: the outputs are the inputs less one level, the drift tracked at
  // rest (LSB; the noise std is about 6 LSB).
  std::vector<std::string> names;
  const auto out = test::read_csv(dir + "/o.csv", &names);
  REQUIRE(names[3] == "gx_comp");
  const double drift = out[1][7000] - out[3][7000];
  CHECK(std::abs(drift) < 3);
  for (std::size_t k = 7000; k < 7300; ++k)
    REQUIRE(out[1][k] - out[3][k] == doctest::Approx(drift).epsilon(1e-9));
}

TEST_CASE("motion: retention of a slow rate, by its definition, on the shipped MPU-6050") {
  // Retention = sum(out - out on rest alone) / sum(added) over the segment and 2 s after. A
  // rate of 20 sigma is passed through by adaptive: motion, so all of it is kept but for the
  // noise the filter removes from the 2 s after (far below 0.2%); the AR(1) filter is linear, so
  // the same noise cancels and what is left is its gain at zero frequency, about the std ratio
  // it reaches at rest on this nearly white noise (0.50, README): the ratio is the gain.
  const std::vector<double> x = mpu_gx_dps();
  CompensatorOptions o;
  o.n_min = 2000;
  o = motion::with_phase_space(x, o);  // one C-C fit for the runs below
  const double sigma = sample_std(std::span<const double>(x).subspan(0, 2000));
  const auto slow = motion::retention_scenarios(100, sigma, x.size() - 2000);
  REQUIRE(slow.size() >= 6);  // the constants and the ramp fit in 7,986 samples
  const motion::Scenario& c20 = slow[4];
  REQUIRE(c20.name.rfind("constant 20 sigma", 0) == 0);
  REQUIRE(c20.motions.size() == 1);
  CHECK(c20.motions[0].end - c20.motions[0].begin == 5000);
  const auto rest = motion::output_on_rest(x, o, x.size() - 2000);
  const motion::Result pass = motion::evaluate(c20, x, o, 100, nullptr, rest);
  CHECK(pass.retention == doctest::Approx(1).epsilon(0.002));
  CHECK(pass.detect_s == 0);  // 20 sigma is beyond the per-sample gate at once

  CompensatorOptions ar1 = o;
  ar1.method = Method::ar1_kf;
  const auto rest_ar1 = motion::output_on_rest(x, ar1, x.size() - 2000);
  const motion::Result a = motion::evaluate(c20, x, ar1, 100, nullptr, rest_ar1);
  const motion::Result a1 = motion::evaluate(slow[1], x, ar1, 100, nullptr, rest_ar1);
  CHECK(a.retention == doctest::Approx(a1.retention).epsilon(0.001));  // linear: any size
  CHECK(a.retention == doctest::Approx(a.rest_ratio_before).epsilon(0.1));
  CHECK(a.retention < 0.6);
  CHECK(std::isnan(a.detect_s));  // the AR(1) filter judges nothing
  // Without an output on rest there is no retention.
  CHECK(std::isnan(motion::evaluate(c20, x, o, 100).retention));

  // The ideal rule's: 1 + sum(noise - prior mean) / sum(added) over the same samples, whatever
  // the filter; the noise's share shrinks as the rate grows.
  const motion::Scenario& c1 = slow[1];
  const std::size_t a0 = c1.motions[0].begin, after = c1.motions[0].end + 200;
  double m0 = 0, noise = 0, added = 0;
  for (std::size_t k = 0; k < 2000; ++k) m0 += x[k] / 2000;
  for (std::size_t k = a0; k < after; ++k) {
    noise += x[2000 + k] - m0;
    added += c1.truth[k];
  }
  const double ideal1 = motion::evaluate(c1, x, o, 100).retention_ideal;
  CHECK(ideal1 == doctest::Approx(1 + noise / added).epsilon(1e-9));
  CHECK(a1.retention_ideal == doctest::Approx(ideal1).epsilon(1e-12));
  CHECK(std::abs(a.retention_ideal - 1) ==
        doctest::Approx(std::abs(ideal1 - 1) / 20).epsilon(1e-6));
}

TEST_CASE("motion: the mixed scenario, by its definition") {
  const motion::Scenario s = motion::mixed_scenario(100, 0.05);
  REQUIRE(s.truth.size() == 60000);  // 10 minutes at 100 Hz
  REQUIRE(s.motions.size() >= 8);
  // Rest first and last, and between motions 10 to 60 s of it.
  CHECK(s.motions.front().begin >= 1000);
  CHECK(s.motions.front().begin <= 6000);
  CHECK(s.truth.size() - s.motions.back().end >= 1000);
  for (std::size_t i = 1; i < s.motions.size(); ++i) {
    const std::size_t gap = s.motions[i].begin - s.motions[i - 1].end;
    CHECK(gap >= 1000);
    CHECK(gap <= 6000);
  }
  std::size_t turns = 0, slow = 0, sines = 0;
  for (const motion::Motion& m : s.motions) {
    double peak = 0, angle = 0;
    for (std::size_t k = m.begin; k < m.end; ++k) {
      peak = std::max(peak, std::abs(s.truth[k]));
      angle += s.truth[k] / 100;
    }
    CHECK(m.angle == doctest::Approx(angle));
    if (m.kind == "turn") {
      ++turns;
      CHECK(std::abs(angle) >= 30 - 1e-9);
      CHECK(std::abs(angle) <= 180 + 1e-9);
      CHECK(peak <= 200);
    } else if (m.kind == "constant") {
      ++slow;
      CHECK(peak >= 0.05);  // 1 to 4 sigma
      CHECK(peak <= 0.2);
    } else {
      ++sines;
    }
  }
  CHECK(turns >= 2);
  CHECK(slow >= 2);
  CHECK(sines >= 4);
  for (std::size_t k = 0; k < s.truth.size(); ++k) {
    const bool in = std::any_of(s.motions.begin(), s.motions.end(),
                                [&](const motion::Motion& m) { return k >= m.begin && k < m.end; });
    if (!in) REQUIRE(s.truth[k] == 0);
  }
  // The same on every call and machine: a fixed seed, no distribution of <random>.
  CHECK(motion::mixed_scenario(100, 0.05).truth == s.truth);
}

TEST_CASE("motion: the mixed scenario's draws are made in one order, whatever the compiler") {
  // By definition: std::mt19937 seeded 2019, each draw u(a, b) = a + (b - a) g / 2^32; first the
  // rest (10 to 60 s), then the turn's peak (10 to 200 deg/s), then its angle (30 to 180 deg).
  std::mt19937 gen(2019);
  const auto u = [&](double a, double b) { return a + (b - a) * (gen() / 4294967296.0); };
  const double rate = 100, rest_s = u(10, 60), peak = u(10, 200), angle = u(30, 180);
  const motion::Scenario s = motion::mixed_scenario(rate, 0.05);
  REQUIRE(!s.motions.empty());
  const motion::Motion& m = s.motions.front();
  CHECK(m.begin == static_cast<std::size_t>(std::lround(rest_s * rate)));
  CHECK(m.end - m.begin == static_cast<std::size_t>(std::lround(2 * angle / peak * rate)));
  CHECK(m.angle == doctest::Approx(angle).epsilon(1e-3));
  const double top = *std::max_element(s.truth.begin() + static_cast<std::ptrdiff_t>(m.begin),
                                       s.truth.begin() + static_cast<std::ptrdiff_t>(m.end));
  CHECK(top == doctest::Approx(peak).epsilon(1e-3));
}

TEST_CASE("motion: a short recording is extended mirrored, without a jump or a repeat") {
  const std::vector<double> x = {1, 2, 3, 4};
  CHECK(motion::extend_by_mirroring(x, 11) == std::vector<double>{1, 2, 3, 4, 3, 2, 1, 2, 3, 4, 3});
  CHECK(motion::extend_by_mirroring(x, 3) == x);  // long enough already: itself
}

TEST_CASE("motion: the angle error, by its definition") {
  motion::Scenario s;
  s.truth = {0, 1, 2, 0};
  // The output bias + truth + 0.5: the error grows by 0.5 dt per sample.
  const std::vector<double> out = {10.5, 11.5, 12.5, 10.5};
  const motion::AngleError a = motion::angle_error(out, s, 10, 2);
  CHECK(a.final_deg == doctest::Approx(1.0));
  CHECK(a.max_deg == doctest::Approx(1.0));
  CHECK(a.rms_deg == doctest::Approx(std::sqrt((0.0625 + 0.25 + 0.5625 + 1) / 4)));
}

namespace {

// The mixed scenario on one axis: the RMS angle error of each of adaptive motion, rest_level
// (the default), the paper's filter and the AR(1) baseline, over that of the raw rate minus the
// prior mean.
struct AngleRatios {
  double motion, rest_level, paper, ar1;
};
AngleRatios angle_ratios(const std::vector<double>& x, int n_min, double rate) {
  CompensatorOptions o;
  o.n_min = n_min;
  const double sigma = sample_std(std::span<const double>(x).subspan(0, n_min));
  const motion::Scenario s = motion::mixed_scenario(rate, sigma);
  const auto noise =
      motion::extend_by_mirroring(x, static_cast<std::size_t>(n_min) + s.truth.size());
  o = motion::with_phase_space(noise, o);  // one C-C fit for the three runs that fit one
  const double bias = mean(std::span<const double>(x).subspan(0, n_min));
  std::vector<double> raw(s.truth.size());
  for (std::size_t k = 0; k < raw.size(); ++k) raw[k] = noise[n_min + k] + s.truth[k];
  const double raw_rms = motion::angle_error(raw, s, bias, rate).rms_deg;
  const auto ratio = [&](CompensatorOptions c) {
    std::vector<double> out;
    motion::evaluate(s, noise, c, rate, &out);
    const std::span<const double> after(out.data() + n_min, s.truth.size());
    return motion::angle_error(after, s, bias, rate).rms_deg / raw_rms;
  };
  CompensatorOptions mo = o, rl = o, paper = o, ar1 = o;
  mo.adaptive = Adaptive::motion;
  rl.adaptive = Adaptive::rest_level;
  paper.adaptive = Adaptive::none;
  ar1.method = Method::ar1_kf;
  return {ratio(mo), ratio(rl), ratio(paper), ratio(ar1)};
}

// Item 6's targets for one recording's axes: the mean at most 0.5 of raw's, no axis above 0.7,
// and each axis below the paper's filter and the AR(1) baseline.
void check_angle_targets(const std::vector<AngleRatios>& axes) {
  double sum = 0;
  for (const AngleRatios& a : axes) {
    sum += a.rest_level;
    CHECK(a.rest_level <= 0.7);
    CHECK(a.rest_level < a.paper);
    CHECK(a.rest_level < a.ar1);
  }
  CHECK(sum / static_cast<double>(axes.size()) <= 0.5);
}

}  // namespace

TEST_CASE(
    "motion: the integrated angle of the mixed scenario, rest_level against the others, "
    "on the shipped MPU-6050") {
  // docs/MOTION.md, "The angle a user integrates": rest_level, the default, meets the targets
  // on every axis; adaptive: motion, the default before it, does not (0.70, 1.39, 0.73 of raw's).
  std::vector<AngleRatios> axes;
  for (const char* c : {"gx_lsb", "gy_lsb", "gz_lsb"}) {
    auto x = test::read_column(test::kMpu, c);
    for (double& v : x) v /= 131;
    axes.push_back(angle_ratios(x, 2000, 100));
    CAPTURE(c);
    CHECK(axes.back().motion > 0.6);  // the smoothed copy of the noise: not below 0.5 of raw's
  }
  check_angle_targets(axes);
}

TEST_CASE(
    "motion: the integrated angle of the mixed scenario on the ADIS16405 and Memsense "
    "recordings") {
  if (!test::need_shared(
          "the ADIS16405 and Memsense recordings (their licences forbid shipping them)"))
    return;
  const std::string data = *test::shared_dir() + "/data/";
#ifdef DRIFTFLOW_SANITIZED
  // The same code on one recording of each unit under the sanitizers: all five took 148 s
  // there, the longest test of the sanitized suite. The release suite runs them all.
  const std::vector<int> imus = {1};
  const std::vector<const char*> recordings = {"00"};
#else
  const std::vector<int> imus = {1, 2};
  const std::vector<const char*> recordings = {"00", "04", "08"};
#endif
  for (int i : imus) {
    std::vector<AngleRatios> axes;
    for (const char* c : {"gx_dps", "gy_dps", "gz_dps"}) {
      const auto x = test::read_column(data + "adis16405_smac_imudata/adis16405_imu" +
                                           std::to_string(i) + "_static_first320000.csv",
                                       c, 70000);
      axes.push_back(angle_ratios(x, 5000, 100));
    }
    CAPTURE(i);
    check_angle_targets(axes);
  }
  for (const char* r : recordings) {
    std::vector<AngleRatios> axes;
    for (const char* c : {"ch0_dps", "ch1_dps", "ch2_dps"}) {
      const auto x = test::read_column(
          data + "memsense_ansfl_rapidgyrocal/memsense_test_rec" + std::string(r) + ".csv", c);
      axes.push_back(angle_ratios(x, 2000, 250));
    }
    CAPTURE(r);
    check_angle_targets(axes);
  }
}

namespace {

// The default's retention of the constant rates (0.5, 1, 2, 4, 20 sigma) on one axis, each the
// mean of the rate added with either sign (the noise's own wander over the segment adds to one
// what it takes from the other), and the worst rest std ratios before and after the segments.
struct Kept {
  std::vector<double> kept;
  double rest_before = 0, rest_after = 0;
};
Kept constant_retention(const std::vector<double>& x, int n_min, double rate) {
  CompensatorOptions o;  // the defaults
  o.n_min = n_min;
  // rest_level uses no phase space (its RuleType says uses_model = false), so tau and m are
  // given to spare the C-C fit of every run, the most of this test's time under the
  // sanitizers; its output is the same bit for bit ("rest_level's output does not depend on
  // tau and m").
  o.tau = 1;
  o.m = 2;
  const double sigma = sample_std(std::span<const double>(x).subspan(0, n_min));
  const std::size_t after = x.size() - static_cast<std::size_t>(n_min);
  const auto rest = motion::output_on_rest(x, o, after);
  Kept k;
  for (const motion::Scenario& s : motion::retention_scenarios(rate, sigma, after)) {
    if (s.name.rfind("constant", 0) != 0) continue;
    const motion::Result r = motion::evaluate(s, x, o, rate, nullptr, rest);
    k.kept.push_back(r.retention);
    k.rest_before = std::max(k.rest_before, r.rest_ratio_before);
    k.rest_after = std::max(k.rest_after, r.rest_ratio_after);
  }
  REQUIRE(k.kept.size() == 10);  // + then -
  for (std::size_t i = 0; i < 5; ++i) k.kept[i] = (k.kept[i] + k.kept[i + 5]) / 2;
  k.kept.resize(5);
  return k;
}

// Item 2's targets over one recording's axes: of a 1-sigma rate at least `mean_1` kept on
// average and `each_1` on every axis; of 4 and 20 sigma at least `mean_4` on average; the rest
// std ratio at most 0.60 before the segment and 0.65 after it.
void check_retention(const std::vector<Kept>& axes, double mean_1, double each_1, double mean_4) {
  double m1 = 0, m4 = 0, m20 = 0;
  for (const Kept& k : axes) {
    CHECK(k.kept[1] >= each_1);
    m1 += k.kept[1] / static_cast<double>(axes.size());
    m4 += k.kept[3] / static_cast<double>(axes.size());
    m20 += k.kept[4] / static_cast<double>(axes.size());
    CHECK(k.rest_before <= 0.60);
    CHECK(k.rest_after <= 0.65);
  }
  CHECK(m1 >= mean_1);
  CHECK(m4 >= mean_4);
  CHECK(m20 >= mean_4);
}

}  // namespace

TEST_CASE("motion: rest_level's output does not depend on tau and m (it uses no phase space)") {
  auto x = test::read_column(test::kMpu, "gx_lsb");
  for (double& v : x) v /= 131;
  CompensatorOptions estimated;  // tau and m from the C-C method
  estimated.n_min = 2000;
  REQUIRE(estimated.adaptive == Adaptive::rest_level);
  CompensatorOptions given = estimated;
  given.tau = 1;
  given.m = 2;
  const auto a = motion::output_on_rest(x, estimated, x.size() - 2000);
  const auto b = motion::output_on_rest(x, given, x.size() - 2000);
  REQUIRE(a.size() == b.size());
  for (std::size_t k = 0; k < a.size(); ++k) REQUIRE(a[k] == b[k]);
  // The paper's filter does depend on them: the comparison can fail.
  estimated.adaptive = Adaptive::none;
  given.adaptive = Adaptive::none;
  CHECK(motion::output_on_rest(x, estimated, x.size() - 2000) !=
        motion::output_on_rest(x, given, x.size() - 2000));
}

TEST_CASE("motion: with_phase_space fits once what each run would fit, bit for bit") {
  const std::vector<double> x = mpu_gx_dps();
  CompensatorOptions paper;  // the paper's filter: its output depends on tau and m
  paper.n_min = 2000;
  paper.adaptive = Adaptive::none;
  const CompensatorOptions fitted = motion::with_phase_space(x, paper);
  // By definition: the tau and m a Compensator of these options chooses on the prior window.
  Compensator c(paper);
  std::vector<double> out;
  for (std::size_t k = 0; k < 5000; ++k) out.push_back(c.push(x[k]));
  CHECK(fitted.tau == c.tau());
  CHECK(fitted.m == c.m());
  CHECK(fitted.m >= 2);
  const std::vector<double> given = motion::output_on_rest(x, fitted, 3000);
  REQUIRE(given.size() == 3000);
  for (std::size_t k = 0; k < given.size(); ++k) REQUIRE(given[k] == out[2000 + k]);
  // The default rule, which uses no phase space, is given them too: the same prior, clipped
  // and normalised alike, the same choice.
  CompensatorOptions rest;
  rest.n_min = 2000;
  REQUIRE(rest.adaptive == Adaptive::rest_level);
  const CompensatorOptions r = motion::with_phase_space(x, rest);
  CHECK(r.tau == fitted.tau);
  CHECK(r.m == fitted.m);
}

TEST_CASE("motion: with_phase_space leaves options that need no estimate as they are") {
  const std::vector<double> x = mpu_gx_dps();
  CompensatorOptions given;
  given.n_min = 2000;
  given.tau = 3;
  given.m = 4;
  const CompensatorOptions g = motion::with_phase_space(x, given);
  CHECK(g.tau == 3);
  CHECK(g.m == 4);
  CompensatorOptions ar1;
  ar1.n_min = 2000;
  ar1.method = Method::ar1_kf;  // fits no phase space
  const CompensatorOptions a = motion::with_phase_space(x, ar1);
  CHECK(a.tau == 0);
  CHECK(a.m == 0);
}

TEST_CASE("motion: with_phase_space leaves a prior the method cannot use to the run") {
  CompensatorOptions o;
  o.n_min = 2000;
  const std::vector<double> flat(4000, 0.25);  // constant: the fit refuses it
  const CompensatorOptions f = motion::with_phase_space(flat, o);
  CHECK(f.tau == 0);
  CHECK(f.m == 0);
  CHECK_THROWS_AS(motion::output_on_rest(flat, f, 1000), Error);
  // Too short for the prior window: nothing to fit on.
  CHECK(motion::with_phase_space(std::vector<double>(100, 1.0), o).tau == 0);
}

TEST_CASE("motion: the default keeps slow constant rates on the shipped MPU-6050") {
  std::vector<Kept> axes;
  for (const char* c : {"gx_lsb", "gy_lsb", "gz_lsb"}) {
    auto x = test::read_column(test::kMpu, c);
    for (double& v : x) v /= 131;
    axes.push_back(constant_retention(x, 2000, 100));
  }
  check_retention(axes, 0.99, 0.95, 0.995);
}

TEST_CASE("motion: the default keeps slow constant rates on the shared static recordings") {
  if (!test::need_shared(
          "the ADIS16405 and Memsense recordings (their licences forbid shipping them)"))
    return;
  const std::string data = *test::shared_dir() + "/data/";
  for (const char* r : {"00", "04", "08"}) {
    std::vector<Kept> axes;
    for (const char* c : {"ch0_dps", "ch1_dps", "ch2_dps"}) {
      axes.push_back(constant_retention(
          test::read_column(
              data + "memsense_ansfl_rapidgyrocal/memsense_test_rec" + std::string(r) + ".csv", c),
          2000, 250));
    }
    CAPTURE(r);
    check_retention(axes, 0.99, 0.95, 0.995);
  }
  // The ADIS16405's bias wanders by 0.05 to 0.1 sigma over a scenario's minute (docs/MOTION.md,
  // "Signal retention"): one sign alone keeps 94% of 1 sigma on imu2's worst axis (+) and 87%
  // on imu1's (-), which no causal rule can help; the mean of the two signs meets the targets.
  for (int i : {1, 2}) {
    std::vector<Kept> axes;
    for (const char* c : {"gx_dps", "gy_dps", "gz_dps"}) {
      axes.push_back(
          constant_retention(test::read_column(data + "adis16405_smac_imudata/adis16405_imu" +
                                                   std::to_string(i) + "_static_first320000.csv",
                                               c, 40000),
                             5000, 100));
    }
    CAPTURE(i);
    check_retention(axes, 0.99, 0.95, 0.995);
  }
}

TEST_CASE(
    "motion: the min_rate sweep gives, per factor, what rest_level with that min_rate "
    "gives") {
  const std::string dir = test::temp_dir("motion-sweep");
  const test::Run r =
      test::driftflow("motion '" + test::kMpu +
                      "' --column gx_lsb --scale 131 --n-min 2000 --sweep-min-rate 0.5,2 --json '" +
                      dir + "/s.json'");
  REQUIRE_MESSAGE(r.status == 0, r.err);
  CHECK(r.out.find("min_rate trade-off") != std::string::npos);
  std::ifstream f(dir + "/s.json");
  const nlohmann::json j = nlohmann::json::parse(f);
  REQUIRE(j["min_rate_sweep"].size() == 2);
  // The same by the library: rest_level with min_rate = 2 sigma on the 1-sigma constant rate.
  const std::vector<double> x = mpu_gx_dps();
  const double sigma = sample_std(std::span<const double>(x).subspan(0, 2000));
  CompensatorOptions o;
  o.n_min = 2000;
  o.adaptive = Adaptive::rest_level;
  o.min_rate = 2 * sigma;
  o = motion::with_phase_space(x, o);  // one C-C fit for the three runs
  const auto rest = motion::output_on_rest(x, o, x.size() - 2000);
  const auto slow = motion::retention_scenarios(100, sigma, x.size() - 2000);
  REQUIRE(slow[1].name.rfind("constant 1 sigma", 0) == 0);
  REQUIRE(slow[6].name.rfind("constant -1 sigma", 0) == 0);
  const double kept = (motion::evaluate(slow[1], x, o, 100, nullptr, rest).retention +
                       motion::evaluate(slow[6], x, o, 100, nullptr, rest).retention) /
                      2;  // the mean of the two signs
  const nlohmann::json& two = j["min_rate_sweep"][1];
  CHECK(two["factor"] == 2);
  CHECK(two["min_rate"].get<double>() == doctest::Approx(2 * sigma).epsilon(1e-12));
  CHECK(two["kept"][1].get<double>() == doctest::Approx(kept).epsilon(1e-12));
  // A min_rate of twice the rate: the CUSUM takes most of it for bias.
  CHECK(kept < j["min_rate_sweep"][0]["kept"][1].get<double>());
}

TEST_CASE("motion error: the min_rate sweep needs a static recording") {
  const test::Run r =
      test::driftflow("motion '" + test::repo("pipelines/data/ngimu_short_walk_gyro.csv") +
                      "' --column gx_dps --moving --n-min 1000 --sweep-min-rate 1");
  CHECK(r.status == 2);
  CHECK(r.err.find("--sweep-min-rate needs a static recording") != std::string::npos);
}

TEST_CASE("motion error: the min_rate sweep is of rest_level, not of another rule") {
  const test::Run r =
      test::driftflow("motion '" + test::kMpu +
                      "' --column gx_lsb --scale 131 --n-min 2000 --adaptive sage_husa "
                      "--sweep-min-rate 1");
  CHECK(r.status == 2);
  CHECK(r.err.find("--sweep-min-rate sweeps min_rate, a parameter of adaptive rest_level (the "
                   "default); these settings choose adaptive sage_husa") != std::string::npos);
}

TEST_CASE("motion error: a garbled cell after the prior window is named with its line") {
  // Run through the filter, a 1e10 there made it diverge, and the error blamed the filter.
  const std::string dir = test::temp_dir("motion-garbled");
  std::vector<std::string> lines = test::lines_of(test::read_file(test::kMpu));
  std::string& l = lines[3000];  // line 3001
  const std::size_t a = l.find(','), b = l.find(',', a + 1);
  l.replace(a + 1, b - a - 1, "1e10");
  test::write_file(dir + "/m.csv", test::joined(lines));
  const test::Run r =
      test::driftflow("motion '" + dir + "/m.csv' --column gx_lsb --n-min 500 --scenarios motion");
  CHECK(r.status == 2);
  CHECK(r.err.find("m.csv:3001:") != std::string::npos);
  CHECK(r.err.find("1e10 is ") != std::string::npos);
  CHECK(r.err.find("diverged") == std::string::npos);
}

TEST_CASE("motion error: a sweep factor that is not positive is named, in a readable line") {
  // CLI11's check printed its range up to DBL_MAX, a number of some 300 digits.
  const test::Run r = test::driftflow("motion '" + test::kMpu +
                                      "' --column gx_lsb --n-min 2000 --sweep-min-rate 0.5,0");
  CHECK(r.status == 2);
  CHECK(r.err == "driftflow: error: --sweep-min-rate: 0 is not a positive multiple of the std\n");
}

TEST_CASE("motion error: two outputs on one file are refused before any scenario runs") {
  const std::string dir = test::temp_dir("motion-same-out");
  const test::Run r =
      test::driftflow("motion '" + test::kMpu + "' --column gx_lsb --n-min 2000 --json '" + dir +
                      "/m.out' --markdown '" + dir + "/m.out'");
  CHECK(r.status == 2);
  CHECK(r.err.find("--markdown and --json name the same file") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir + "/m.out"));
}

TEST_CASE("motion: --markdown is a report of the same tables, retention beside the std ratio") {
  const std::string dir = test::temp_dir("motion-markdown");
  const test::Run r =
      test::driftflow("motion '" + test::kMpu +
                      "' --column gx_lsb --scale 131 --n-min 2000 --scenarios retention --json '" +
                      dir + "/r.json' --markdown '" + dir + "/report.md'");
  REQUIRE_MESSAGE(r.status == 0, r.err);
  const std::string md = test::read_file(dir + "/report.md");
  CHECK(md.rfind("# driftflow motion: ", 0) == 0);
  CHECK(md.find("says nothing of drift") != std::string::npos);
  CHECK(md.find("| scenario | kept | kept ideal | kept paper | kept AR(1) |") != std::string::npos);
  CHECK(md.find("| rest before | rest after |") != std::string::npos);
  // The 1-sigma row holds the JSON's figures, as the terminal prints them.
  std::ifstream f(dir + "/r.json");
  const nlohmann::json j = nlohmann::json::parse(f);
  const nlohmann::json& one = j["retention"][1];
  REQUIRE(one["scenario"].get<std::string>().rfind("constant 1 sigma", 0) == 0);
  char kept[32];
  std::snprintf(kept, sizeof kept, "| %.3g%% |", 100 * one["chosen"]["retention"].get<double>());
  const std::size_t row = md.find("| " + one["scenario"].get<std::string>() + " |");
  REQUIRE(row != std::string::npos);
  CHECK(md.substr(row, md.find('\n', row) - row).find(kept) != std::string::npos);

  // Both signs: the k-th constant and the (k+5)-th are one rate with either sign, and the
  // table's "kept" is the mean of the two; the ideal's two signs average to exactly 100%.
  const nlohmann::json& minus = j["retention"][6];
  REQUIRE(minus["scenario"].get<std::string>().rfind("constant -1 sigma", 0) == 0);
  const nlohmann::json& both = j["retention_both_signs"][1];
  CHECK(both["sigmas"] == 1);
  CHECK(both["chosen"].get<double>() ==
        doctest::Approx((one["chosen"]["retention"].get<double>() +
                         minus["chosen"]["retention"].get<double>()) /
                        2)
            .epsilon(1e-12));
  CHECK(both["ar1_kf"].get<double>() ==
        doctest::Approx((one["ar1_kf"]["retention"].get<double>() +
                         minus["ar1_kf"]["retention"].get<double>()) /
                        2)
            .epsilon(1e-12));
  CHECK(both["wander"].get<double>() ==
        doctest::Approx(one["retention_ideal"].get<double>() - 1).epsilon(1e-12));
  CHECK((one["retention_ideal"].get<double>() + minus["retention_ideal"].get<double>()) / 2 ==
        doctest::Approx(1).epsilon(1e-12));
  CHECK(md.find("| rate | kept | kept + | kept - | wander | kept paper | kept AR(1) |") !=
        std::string::npos);
}
