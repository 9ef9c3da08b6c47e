// AR(1) fit and the paper's baseline filter: spec section 7, paper eqs. 28-31.
#include <cmath>
#include <fstream>
#include <vector>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include <driftflow/ar1_kalman.hpp>
#include <driftflow/error.hpp>

#include "support.hpp"

using namespace driftflow;

TEST_CASE("golden: the AR(1) fit and filter reproduce the reference") {
  const auto x = test::read_column(test::repo("tests/data/synthetic_ar1.csv"), "x");
  const auto g = test::read_csv(test::repo("tests/data/akf_paper_synthetic_ar1.csv"));
  std::ifstream f(test::repo("tests/data/akf_paper_synthetic_ar1.json"));
  const nlohmann::json p = nlohmann::json::parse(f);
  const int n_min = p["n_min"];
  const Ar1Fit fit = fit_ar1(std::vector<double>(x.begin(), x.begin() + n_min));
  CHECK(fit.phi == doctest::Approx(p["ar1_phi"].get<double>()).epsilon(1e-12));
  CHECK(fit.w == doctest::Approx(p["ar1_w"].get<double>()).epsilon(1e-12));
  Ar1Kalman kf(fit);
  double worst = 0;
  for (std::size_t i = 0; i < g[0].size(); ++i) {
    const auto row = static_cast<std::size_t>(g[0][i]);
    worst = std::max(worst, std::abs(kf.update(x[row]) - g[3][i]));
  }
  MESSAGE("largest difference from the golden AR(1) outputs: " << worst);
  CHECK(worst < 1e-9);
}

TEST_CASE("the fit recovers phi and the noise variance of a long AR(1) series") {
  test::Noise noise(42);
  std::vector<double> x(200000);
  double a = 0;
  for (double& v : x) v = 5.0 + (a = 0.7 * a + 0.3 * noise.normal());
  const Ar1Fit fit = fit_ar1(x);
  CHECK(fit.mean == doctest::Approx(5.0).epsilon(0.01));
  CHECK(fit.phi == doctest::Approx(0.7).epsilon(0.01));
  CHECK(fit.w == doctest::Approx(0.09).epsilon(0.02));
  CHECK(fit.variance == doctest::Approx(0.09 / (1 - 0.49)).epsilon(0.03));
}

TEST_CASE("the filter's first step follows the equations") {
  Ar1Fit fit;
  fit.mean = 1.0;
  fit.phi = 0.5;
  fit.w = 0.2;
  fit.variance = 0.4;
  Ar1Kalman kf(fit);
  // x = 0.5 * 0 = 0; p = 0.25 * 0.4 + 0.2 = 0.3; K = 0.3 / 0.7; x = K * (3 - 1)
  CHECK(kf.update(3.0) == doctest::Approx(1.0 + 0.3 / 0.7 * 2.0));
}

TEST_CASE("a constant series cannot be fitted") {
  CHECK_THROWS_AS(fit_ar1(std::vector<double>(100, 2.0)), Error);
  CHECK_THROWS_AS(fit_ar1(std::vector<double>{1.0, 2.0}), Error);
}
