// Metrics: spec section 8.
#include <cmath>
#include <vector>

#include <doctest/doctest.h>

#include <driftflow/metrics.hpp>

#include "support.hpp"

using namespace driftflow;

TEST_CASE("sample standard deviation uses N-1") {
  CHECK(sample_std(std::vector<double>{1, 2, 3, 4}) == doctest::Approx(std::sqrt(5.0 / 3.0)));
  CHECK(std::isnan(sample_std(std::vector<double>{1})));
}

TEST_CASE("overlapping Allan deviation of a short series by hand") {
  // rate 1, 3, 2, 5 with dt = 1: theta = 0, 1, 4, 6, 11; n = 1 gives the second differences
  // 2, -1, 3 over N - 2n + 1 = 3 terms: sigma^2 = 14 / (2 * 1 * 3).
  const AllanDeviation a = allan_deviation(std::vector<double>{1, 3, 2, 5}, 1.0);
  REQUIRE(a.tau.size() == 1);
  CHECK(a.tau[0] == 1.0);
  CHECK(a.adev[0] == doctest::Approx(std::sqrt(14.0 / 6.0)));
}

TEST_CASE("white noise: sigma(tau) = sigma / sqrt(n), ARW = sigma sqrt(dt)") {
  test::Noise noise(1);
  std::vector<double> x(200000);
  for (double& v : x) v = 3.0 + 0.5 * noise.normal();
  const double dt = 0.01;
  const AllanDeviation a = allan_deviation(x, dt);
  for (std::size_t i = 0; i < a.tau.size(); ++i) {
    if (a.cluster[i] > 1000) break;  // few independent clusters beyond
    CHECK(a.adev[i] == doctest::Approx(0.5 / std::sqrt(double(a.cluster[i]))).epsilon(0.06));
  }
  CHECK(angle_random_walk(a) == doctest::Approx(0.5 * std::sqrt(dt)).epsilon(0.05));
}

TEST_CASE("a constant rate has zero Allan deviation") {
  const AllanDeviation a = allan_deviation(std::vector<double>(1000, 0.7), 0.1);
  for (double v : a.adev) CHECK(v == doctest::Approx(0.0).epsilon(1e-12));
}

TEST_CASE("cluster sizes are log-spaced and unique") {
  const AllanDeviation a = allan_deviation(std::vector<double>(10001, 0.0), 1.0, 10);
  for (std::size_t i = 1; i < a.cluster.size(); ++i) CHECK(a.cluster[i] > a.cluster[i - 1]);
  CHECK(a.cluster.front() == 1);
  CHECK(a.cluster.back() <= 5000);
}

TEST_CASE("bias instability is the minimum over 0.664") {
  AllanDeviation a;
  a.tau = {1, 10, 100};
  a.adev = {3.0, 0.664, 1.0};
  CHECK(bias_instability(a) == doctest::Approx(0.664 / std::sqrt(2 * std::log(2.0) / M_PI)));
  CHECK(bias_instability(a) == doctest::Approx(1.0).epsilon(1e-3));
}

TEST_CASE("the integrated angle of a bias-removed constant rate is rate times time") {
  const std::vector<double> rate(101, 2.5);
  const auto theta = integrate_angle(rate, 0.01, 0.5);
  CHECK(theta.front() == 0.0);
  CHECK(theta.back() == doctest::Approx(2.0 * 1.0));
  std::vector<double> t(101);
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = 0.01 * i * i / 100.0;  // uneven steps
  CHECK(integrate_angle(rate, t, 0.5).back() == doctest::Approx(2.0 * t.back()));
}
