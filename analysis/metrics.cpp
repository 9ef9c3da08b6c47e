#include <algorithm>
#include <cmath>
#include <limits>

#include <driftflow/metrics.hpp>

namespace driftflow {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

double mean(std::span<const double> x) {
  if (x.empty()) return kNaN;
  double s = 0;
  for (double v : x) s += v;
  return s / static_cast<double>(x.size());
}

double sample_std(std::span<const double> x) {
  if (x.size() < 2) return kNaN;
  const double mu = mean(x);
  double ss = 0;
  for (double v : x) ss += (v - mu) * (v - mu);
  return std::sqrt(ss / static_cast<double>(x.size() - 1));
}

AllanDeviation allan_deviation(std::span<const double> rate, double dt, int per_decade) {
  AllanDeviation a;
  const std::size_t N = rate.size();
  if (N < 3 || !(dt > 0) || per_decade < 1) return a;
  // Angle of the demeaned rate, in units of dt: theta_k / dt.
  const double mu = mean(rate);
  std::vector<double> theta(N + 1, 0.0);
  for (std::size_t i = 0; i < N; ++i) theta[i + 1] = theta[i] + (rate[i] - mu);
  a.samples = N;
  const std::size_t n_max = (N - 1) / 2;
  std::size_t last = 0;
  for (int j = 0;; ++j) {
    const auto n = static_cast<std::size_t>(std::floor(std::pow(10.0, j / double(per_decade))));
    if (n > n_max) break;
    if (n == last) continue;
    last = n;
    const std::size_t terms = N + 1 - 2 * n;
    double sum = 0;
    for (std::size_t k = 0; k < terms; ++k) {
      const double d = theta[k + 2 * n] - 2.0 * theta[k + n] + theta[k];
      sum += d * d;
    }
    // theta is in units of dt, so (theta dt)^2 / (2 (n dt)^2) = theta^2 / (2 n^2).
    const double nn = static_cast<double>(n);
    a.cluster.push_back(n);
    a.tau.push_back(nn * dt);
    a.adev.push_back(std::sqrt(sum / (2.0 * nn * nn * static_cast<double>(terms))));
  }
  return a;
}

namespace {
// Points [0, usable) rest on at least kMinClusters clusters (all when N is not known).
std::size_t usable(const AllanDeviation& a) {
  if (a.samples == 0) return a.tau.size();
  std::size_t k = 0;
  while (k < a.cluster.size() &&
         static_cast<double>(a.samples) / static_cast<double>(a.cluster[k]) >= kMinClusters) {
    ++k;
  }
  return k;
}
}  // namespace

double angle_random_walk(const AllanDeviation& a) {
  const std::size_t n = usable(a);
  if (n < 2) return kNaN;
  std::size_t best = 0;
  double best_gap = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < n; ++i) {
    if (!(a.adev[i] > 0 && a.adev[i + 1] > 0)) continue;
    const double slope = (std::log10(a.adev[i + 1]) - std::log10(a.adev[i])) /
                         (std::log10(a.tau[i + 1]) - std::log10(a.tau[i]));
    const double gap = std::abs(slope + 0.5);
    if (gap < best_gap) {
      best_gap = gap;
      best = i;
    }
  }
  if (!std::isfinite(best_gap)) return kNaN;
  // sigma(tau) = N / sqrt(tau) through (tau_i, sigma_i): N = sigma_i sqrt(tau_i).
  return a.adev[best] * std::sqrt(a.tau[best]);
}

double bias_instability(const AllanDeviation& a) {
  const std::size_t n = usable(a);
  if (n == 0) return kNaN;
  return *std::min_element(a.adev.begin(), a.adev.begin() + static_cast<std::ptrdiff_t>(n)) /
         std::sqrt(2.0 * std::log(2.0) / M_PI);
}

std::vector<double> integrate_angle(std::span<const double> rate, std::span<const double> t,
                                    double bias) {
  std::vector<double> theta(rate.size(), 0.0);
  for (std::size_t k = 1; k < rate.size() && k < t.size(); ++k) {
    theta[k] = theta[k - 1] + 0.5 * (rate[k] + rate[k - 1] - 2.0 * bias) * (t[k] - t[k - 1]);
  }
  return theta;
}

std::vector<double> integrate_angle(std::span<const double> rate, double dt, double bias) {
  std::vector<double> theta(rate.size(), 0.0);
  for (std::size_t k = 1; k < rate.size(); ++k) {
    theta[k] = theta[k - 1] + 0.5 * (rate[k] + rate[k - 1] - 2.0 * bias) * dt;
  }
  return theta;
}

}  // namespace driftflow
