// CcEstimate: spec section 3, paper eqs. 8-17, against the golden values and a direct
// implementation of the formulas.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>
#include <tbb/task_arena.h>

#include <driftflow/cc_estimate.hpp>
#include <driftflow/error.hpp>
#include <driftflow/normaliser.hpp>
#include <driftflow/outlier_clip.hpp>

#include "support.hpp"

using namespace driftflow;

namespace {

// The spec's input: the first n samples after the 3-sigma clip and the [-1, 1] normalisation.
std::vector<double> prepared(std::vector<double> x) {
  const OutlierClip clip = OutlierClip::fit(x);
  clip.clamp_prior(x);
  const Normaliser n = Normaliser::fit(x);
  for (double& v : x) v = n.forward(v);
  return x;
}

void check_against_golden(const CcResult& r, const std::string& curves, const std::string& choice) {
  const auto g = test::read_csv(curves);  // t, s_bar, ds_bar, s_cor
  REQUIRE(g[0].size() == r.curves.s_bar.size());
  double worst = 0;
  for (std::size_t i = 0; i < g[0].size(); ++i) {
    worst =
        std::max({worst, std::abs(g[1][i] - r.curves.s_bar[i]),
                  std::abs(g[2][i] - r.curves.ds_bar[i]), std::abs(g[3][i] - r.curves.s_cor[i])});
  }
  MESSAGE("largest difference from the golden curves: " << worst);
  CHECK(worst < 1e-12);
  std::ifstream f(choice);
  const nlohmann::json j = nlohmann::json::parse(f);
  CHECK(r.tau == j["tau"].get<int>());
  CHECK(r.tau_w == j["tau_w"].get<int>());
  CHECK(r.m == j["m"].get<int>());
  CHECK(r.m_unclamped == j["m_unclamped"].get<int>());
  CHECK(r.tau_localmin_ds == j["tau_localmin_dS"].get<int>());
  CHECK(r.tau_zero_s == j["tau_zero_S"].get<int>());
}

// The formulas of spec section 3 written out directly: every pair, every dimension, every
// radius, no shared work.
CcCurves direct(const std::vector<double>& y, int t_max) {
  const int N = static_cast<int>(y.size());
  double mu = 0;
  for (double v : y) mu += v;
  mu /= N;
  double ss = 0;
  for (double v : y) ss += (v - mu) * (v - mu);
  const double sigma = std::sqrt(ss / (N - 1));
  CcCurves c;
  for (int t = 1; t <= t_max; ++t) {
    const int n = N / t;
    double S[4][4] = {};
    for (int s = 0; s < t; ++s) {
      std::vector<double> z(n);
      for (int i = 0; i < n; ++i) z[i] = y[s + i * t];
      for (int j = 1; j <= 4; ++j) {
        const double r = j * sigma / 2;
        auto C = [&](int m) {
          const int M = n - m + 1;
          long long count = 0;
          for (int a = 0; a < M; ++a)
            for (int b = a + 1; b < M; ++b) {
              double d = 0;
              for (int q = 0; q < m; ++q) d = std::max(d, std::abs(z[a + q] - z[b + q]));
              count += d <= r;
            }
          return 2.0 * count / (double(M) * (M - 1));
        };
        const double c1 = C(1);
        for (int m = 2; m <= 5; ++m) S[m - 2][j - 1] += C(m) - std::pow(c1, m);
      }
    }
    double sb = 0, dsb = 0;
    for (int m = 0; m < 4; ++m) {
      double lo = 1e300, hi = -1e300;
      for (int j = 0; j < 4; ++j) {
        const double v = S[m][j] / t;
        sb += v;
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
      dsb += hi - lo;
    }
    c.s_bar.push_back(sb / 16);
    c.ds_bar.push_back(dsb / 4);
    c.s_cor.push_back(dsb / 4 + std::abs(sb / 16));
  }
  return c;
}

CcCurves flat_curves(int t_max) {
  CcCurves c;
  c.s_bar.assign(t_max, 1.0);
  c.ds_bar.assign(t_max, 1.0);
  c.s_cor.assign(t_max, 1.0);
  return c;
}

}  // namespace

TEST_CASE("golden: C-C curves and choice of the synthetic AR(1) series") {
  const auto y = prepared(test::read_column(test::repo("tests/data/synthetic_ar1.csv"), "x", 5000));
  const CcResult r = CcEstimate()(y);
  check_against_golden(r, test::repo("tests/data/cc_synthetic_ar1_curves.csv"),
                       test::repo("tests/data/cc_synthetic_ar1_choice.json"));
  CHECK(r.warnings.empty());
}

TEST_CASE("golden: C-C curves and choice of the ADIS16405 recording (real, quantised)") {
  if (!test::need_shared("the ADIS16405 C-C golden case (its licence forbids shipping the data)"))
    return;
  const std::string dir = *test::shared_dir();
  const auto y = prepared(test::read_column(
      dir + "/data/adis16405_smac_imudata/adis16405_imu1_static_first320000.csv", "gx_dps", 5000));
  const CcResult r = CcEstimate()(y);
  check_against_golden(r, dir + "/golden/cc_adis16405_imu1_gx_curves.csv",
                       dir + "/golden/cc_adis16405_imu1_gx_choice.json");
  // m_unclamped = 6 is clamped to m_max = 5, and that is reported.
  REQUIRE(r.warnings.size() == 1);
  CHECK(r.warnings[0].find("clamped") != std::string::npos);
}

TEST_CASE("the curves equal a direct implementation of the formulas") {
  test::Noise noise(7);
  std::vector<double> y(600);
  double a = 0;
  for (double& v : y) v = a = 0.6 * a + noise.normal();
  const CcCurves fast = CcEstimate::statistics(y, 20);
  const CcCurves ref = direct(y, 20);
  for (int t = 0; t < 20; ++t) {
    CHECK(fast.s_bar[t] == doctest::Approx(ref.s_bar[t]).epsilon(1e-12));
    CHECK(fast.ds_bar[t] == doctest::Approx(ref.ds_bar[t]).epsilon(1e-12));
    CHECK(fast.s_cor[t] == doctest::Approx(ref.s_cor[t]).epsilon(1e-12));
  }
}

TEST_CASE("the curves do not depend on the number of threads") {
  const auto y = prepared(test::read_column(test::repo("tests/data/synthetic_ar1.csv"), "x", 5000));
  CcCurves one, all;
  tbb::task_arena(1).execute([&] { one = CcEstimate::statistics(y, 200); });
  tbb::task_arena(tbb::task_arena::automatic).execute([&] {
    all = CcEstimate::statistics(y, 200);
  });
  CHECK(one.s_bar == all.s_bar);
  CHECK(one.ds_bar == all.ds_bar);
  CHECK(one.s_cor == all.s_cor);
}

TEST_CASE("tau: the first local minimum of dS_bar, strict on the left, not on the right") {
  CcCurves c = flat_curves(10);
  c.ds_bar = {5, 4, 3.9, 3, 3.5, 2, 1, 1, 1, 1};  // t = 2 and 3 still fall, t = 4 is a minimum
  CcResult r = CcEstimate().choose(c);
  CHECK(r.tau_localmin_ds == 4);
  CHECK(r.tau == 4);
  c.ds_bar = {5, 4, 4, 3, 3.5, 2, 1, 1, 1, 1};  // dS_bar(2) <= dS_bar(3): t = 2
  CHECK(CcEstimate().choose(c).tau == 2);
  c.ds_bar = {5, 5, 4, 4.5, 3.5, 2, 1, 1, 1, 1};  // dS_bar(2) = dS_bar(1) is no fall: t = 3
  CHECK(CcEstimate().choose(c).tau == 3);
}

TEST_CASE("tau_rule s_bar_zero: the first zero or sign change of S_bar") {
  CcCurves c = flat_curves(8);
  c.s_bar = {0.3, 0.2, 0.1, -0.1, -0.2, 0.1, 0.2, 0.3};
  c.ds_bar = {5, 4, 3, 2, 1, 2, 3, 4};
  CcOptions o;
  o.tau_rule = TauRule::s_bar_zero;
  const CcResult r = CcEstimate(o).choose(c);
  CHECK(r.tau_zero_s == 4);
  CHECK(r.tau == 4);
  CHECK(r.tau_localmin_ds == 5);
  c.s_bar[1] = 0.0;
  CHECK(CcEstimate(o).choose(c).tau_zero_s == 2);
}

TEST_CASE("tau falls back to the other rule, then to 1, with a warning") {
  CcCurves c = flat_curves(6);
  c.ds_bar = {6, 5, 4, 3, 2, 1};  // no local minimum
  c.s_bar = {1, 1, -1, -1, -1, -1};
  CcResult r = CcEstimate().choose(c);
  CHECK(r.tau == 3);
  REQUIRE_FALSE(r.warnings.empty());  // (the flat S_cor also gives m = 1, clamped: a warning)
  CHECK(r.warnings[0] ==
        "no local minimum of dS_bar in t = 1..6; tau taken from the first zero "
        "crossing of S_bar");
  c.s_bar = {1, 1, 1, 1, 1, 1};
  r = CcEstimate().choose(c);
  CHECK(r.tau == 1);
  CHECK(r.warnings[0].find("tau = 1") != std::string::npos);
}

TEST_CASE("tau_w: the global minimum of S_cor, the first on ties, at t_max it warns") {
  CcCurves c = flat_curves(6);
  c.ds_bar = {3, 1, 2, 2, 2, 2};
  c.s_cor = {5, 4, 2, 3, 2, 9};
  CcResult r = CcEstimate().choose(c);
  CHECK(r.tau_w == 3);
  CHECK(r.warnings.empty());
  c.s_cor = {5, 4, 3, 3, 3, 1};
  r = CcEstimate().choose(c);
  CHECK(r.tau_w == 6);
  REQUIRE(r.warnings.size() == 1);
  CHECK(r.warnings[0].find("t_max") != std::string::npos);
}

TEST_CASE("m = round(tau_w / tau) + 1 with halves up, or floor, clamped to [2, m_max]") {
  const CcEstimate round_rule;
  CHECK(round_rule.dimension_unclamped(6, 4) == 3);   // 1.5 rounds up to 2
  CHECK(round_rule.dimension_unclamped(5, 4) == 2);   // 1.25 -> 1
  CHECK(round_rule.dimension_unclamped(16, 3) == 6);  // 5.33 -> 5
  CHECK(round_rule.dimension(16, 3) == 5);
  CHECK(round_rule.dimension(1, 4) == 2);  // 0.25 -> 0, m = 1, clamped to 2
  CcOptions o;
  o.m_rule = MRule::floor;
  o.m_max = 3;
  const CcEstimate floor_rule(o);
  CHECK(floor_rule.dimension_unclamped(7, 4) == 2);
  CHECK(floor_rule.dimension(16, 3) == 3);
}

TEST_CASE("fewer than 500 samples is an error") {
  const std::vector<double> y(499, 0.5);
  CHECK_THROWS_WITH_AS(CcEstimate()(y), doctest::Contains("at least 500"), Error);
}

TEST_CASE("a t_max too large for the data says which t_max would fit") {
  test::Noise noise(3);
  std::vector<double> y(1000);
  for (double& v : y) v = noise.normal();
  CcOptions o;
  o.t_max = 200;  // 1000 / 200 = 5 points per subseries
  CHECK_THROWS_WITH_AS(CcEstimate{o}(y), doctest::Contains("t_max <= 142 would fit"), Error);
}

TEST_CASE("a non-finite sample is an error naming it") {
  std::vector<double> y(600, 0.0);
  for (std::size_t i = 0; i < y.size(); ++i) y[i] = std::sin(0.1 * i);
  y[321] = INFINITY;
  try {
    CcEstimate()(y);
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(e.sample().value_or(0) == 321);
  }
}
