// adaptive: rest_level (include/driftflow/rest_level.hpp): the rest level at rest, a persistent
// offset found by its CUSUM, the measurement with the drift removed while moving.
#include <cmath>
#include <vector>

#include <doctest/doctest.h>

#include <driftflow/error.hpp>
#include <driftflow/rest_level.hpp>

#include "support.hpp"

using namespace driftflow;

namespace {

std::vector<double> white(std::size_t n, double sd, std::uint64_t seed) {
  test::Noise noise(seed);
  std::vector<double> x(n);
  for (double& v : x) v = sd * noise.normal();
  return x;
}

// The mean of the prior, summed in order as the rule's definition sums it (so that the rest
// level compares equal).
double mean_as_summed(const std::vector<double>& x) {
  double sum = 0;
  for (double v : x) sum += v;
  return sum / static_cast<double>(x.size());
}

}  // namespace

TEST_CASE("rest_level: the CUSUM threshold gives the run length at rest asked for") {
  const auto prior = white(2000, 0.1, 3);
  const RestLevel rl(prior, {.noise_var = 0.01});
  CHECK(rl.k() == doctest::Approx(0.25));  // min_rate 0.5 sigma: k = half of it
  // Siegmund's approximation, evaluated at the threshold found, is the run length asked for.
  CHECK(RestLevel::arl(rl.k(), rl.h(), 0) == doctest::Approx(1e6).epsilon(1e-6));
  // A shift of 1 sigma is found within about 30 samples on average.
  CHECK(RestLevel::arl(rl.k(), rl.h(), 1) < 35);
  CHECK(rl.window() == 144);  // (3 / k)^2
  CHECK_THROWS_AS(RestLevel(prior, {.noise_var = 0}), Error);
}

TEST_CASE("rest_level: at rest the output is the prior's mean, and false alarms are rare") {
  const auto prior = white(2000, 0.1, 5);
  const double m0 = mean_as_summed(prior);
  RestLevel rl(prior, {.noise_var = 0.01});
  const auto rest = white(40000, 0.1, 6);
  std::size_t flat = 0, passed = 0;
  for (double z : rest) {
    const bool was_moving = rl.moving();
    const double out = rl.update(z);
    flat += out == m0 ? 1 : 0;
    // At rest, a sample beyond the pass gate (3 sigma) is output as measured, drift removed.
    if (out != m0 && !rl.moving() && !was_moving) {
      ++passed;
      CHECK(std::abs(z - rl.bias()) > 3 * 0.1 - 1e-12);
      CHECK(out == doctest::Approx(z - (rl.bias() - m0)));
    }
  }
  // Two one-sided tests of 10^6 samples each on white noise: a false alarm in 40,000 samples
  // is unlikely; white noise puts 0.27% of its samples beyond 3 sigma.
  CHECK(rl.motion_episodes() <= 2);
  CHECK(passed <= 40000 * 0.0027 * 1.5);
  CHECK(passed >= 40000 * 0.0027 / 1.5);
  CHECK(flat + passed + rl.motion_samples() == 40000);
}

TEST_CASE("rest_level: a persistent offset of one sigma is found and kept, drift removed") {
  const auto prior = white(2000, 0.1, 7);
  const double m0 = mean_as_summed(prior);
  RestLevel rl(prior, {.noise_var = 0.01});
  auto z = white(8000, 0.1, 8);
  for (std::size_t k = 500; k < 5500; ++k) z[k] += 0.1;  // 1 sigma, no single sample shows it
  std::size_t found = 0, rested = 0;
  for (std::size_t k = 0; k < z.size(); ++k) {
    const double out = rl.update(z[k]);
    if (k >= 500 && k < 5500 && rl.moving()) {
      if (!found) found = k;
      CHECK(out == doctest::Approx(z[k] - (rl.bias() - m0)));  // the input, drift removed
    }
    if (k >= 5500 && !rested && !rl.moving()) rested = k;
  }
  REQUIRE(found > 0);
  CHECK(found - 500 < 100);
  REQUIRE(rested > 0);
  CHECK(rested - 5500 <= rl.window() + 50);  // at rest again a window after the offset ends
  CHECK(rl.motion_episodes() <= 3);
}

TEST_CASE("rest_level: the motion's onset, before the alarm, is not taken as bias") {
  // The CUSUM needs some samples to see a half-sigma offset; the bias must not follow the
  // offset meanwhile. At the alarm it goes back to its value when the sum was last 0, so it
  // moves far less than a bias that followed every sample before the alarm (memory: the
  // prior's length).
  const auto prior = white(2000, 0.1, 9);
  RestLevel rl(prior, {.noise_var = 0.01});
  auto z = white(3000, 0.1, 10);
  for (std::size_t k = 300; k < z.size(); ++k) z[k] += 0.05;
  double before = 0, followed = 0;
  std::size_t k = 0;
  for (; k < z.size() && !rl.moving(); ++k) {
    if (k == 300) before = followed = rl.bias();
    if (k >= 300) followed += (z[k] - followed) / 2000;
    rl.update(z[k]);
  }
  REQUIRE(rl.moving());
  REQUIRE(k > 310);  // not a false alarm before the offset, and not at once
  CHECK(std::abs(rl.bias() - before) < 0.25 * std::abs(followed - before));
}
