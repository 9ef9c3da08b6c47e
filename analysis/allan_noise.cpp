// Confidence intervals, noise identification and units of the Allan analysis
// (include/driftflow/allan.hpp, docs/ALLAN.md).
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <driftflow/allan.hpp>
#include <driftflow/error.hpp>

namespace driftflow {

namespace {

// Not kNaN: metrics.cpp has one in this namespace too, and a unity build may compile both in
// one source.
constexpr double kNotANumber = std::numeric_limits<double>::quiet_NaN();

// The regularised lower incomplete gamma function P(a, x): its series for x < a + 1, else one
// minus the continued fraction of Q(a, x) (modified Lentz), both to double precision.
double gamma_p(double a, double x) {
  if (x <= 0) return 0;
  const double log_front = a * std::log(x) - x - std::lgamma(a);
  if (x < a + 1) {
    double term = 1 / a, sum = term;
    for (int n = 1; n < 10000; ++n) {
      term *= x / (a + n);
      sum += term;
      if (std::abs(term) < std::abs(sum) * 1e-17) break;
    }
    return sum * std::exp(log_front);
  }
  constexpr double tiny = 1e-300;
  double b = x + 1 - a, c = 1 / tiny, d = 1 / b, h = d;
  for (int i = 1; i < 10000; ++i) {
    const double an = -i * (i - a);
    b += 2;
    d = an * d + b;
    if (std::abs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1) < 1e-16) break;
  }
  return 1 - std::exp(log_front) * h;
}

}  // namespace

double chi_square_cdf(double x, double k) {
  return gamma_p(k / 2, x / 2);
}

double chi_square_quantile(double p, double k) {
  if (!(p > 0 && p < 1) || !(k > 0)) throw Error("chi-square quantile: needs 0 < p < 1, k > 0");
  // Bisection on a bracket that holds the quantile, then it is exact to a few ulps.
  double lo = 0, hi = std::max(1.0, k);
  while (chi_square_cdf(hi, k) < p) hi *= 2;
  for (int i = 0; i < 200 && hi - lo > 1e-15 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (chi_square_cdf(mid, k) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

void deviation_interval(double dev, double edf, double confidence, double& lo, double& hi) {
  if (!(edf > 0) || !std::isfinite(dev)) {
    lo = hi = kNotANumber;
    return;
  }
  const double a = 1 - confidence;
  lo = dev * std::sqrt(edf / chi_square_quantile(1 - a / 2, edf));
  hi = dev * std::sqrt(edf / chi_square_quantile(a / 2, edf));
}

double allan_edf(double N, double m, int alpha) {
  // NIST SP 1065 (Riley 2008), Table 5: the simple approximations for the overlapping Allan
  // variance, N phase points, averaging factor m.
  switch (alpha) {
    case 2:
      return (N + 1) * (N - 2 * m) / (2 * (N - m));
    case 1: {
      const double a = std::log((N - 1) / (2 * m)), b = std::log((2 * m + 1) * (N - 1) / 4);
      return std::exp(std::sqrt(a * b));
    }
    case 0:
      return (3 * (N - 1) / (2 * m) - 2 * (N - 2) / N) * (4 * m * m) / (4 * m * m + 5);
    case -1:
      if (m == 1) return 2 * (N - 2) * (N - 2) / (2.3 * N - 4.9);
      return 5 * N * N / (4 * m * (N + 3 * m));
    default:  // -2
      return (N - 2) / (m * (N - 3) * (N - 3)) * ((N - 1) * (N - 1) - 3 * m * (N - 1) + 4 * m * m);
  }
}

int noise_alpha(double mu) {
  if (mu < -1.5) return 2;
  return std::clamp(static_cast<int>(std::lround(-mu - 1)), -2, 2);
}

namespace {

// The slope of the Allan deviation between points i and i + 1 (log-log).
double segment_slope(std::span<const double> tau, std::span<const double> adev, std::size_t i) {
  return std::log(adev[i + 1] / adev[i]) / std::log(tau[i + 1] / tau[i]);
}

// The term of slope `slope` whose line is adev = c tau^slope, value = c * factor: fitted (in
// log space, the slope held) through the longest run of segments whose slope is within 0.25 of
// it among the points first..last, else an upper bound from the point (of all) where the line
// of that slope lies lowest.
NoiseTerm read_term(std::span<const double> tau, std::span<const double> adev, double slope,
                    double factor, std::size_t first, std::size_t last) {
  NoiseTerm t;
  const std::size_t n = tau.size();
  if (n == 0) return t;
  std::size_t best_lo = 0, best_len = 0;
  for (std::size_t i = first; i + 1 < n && i + 1 <= last;) {
    if (!(std::abs(segment_slope(tau, adev, i) - slope) <= 0.25)) {  // a NaN slope too
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j + 1 <= last && j + 1 < n && std::abs(segment_slope(tau, adev, j) - slope) <= 0.25) ++j;
    if (j - i > best_len) best_lo = i, best_len = j - i;  // segments i..j-1, points i..j
    i = j;
  }
  const auto coefficient = [&](std::size_t k) {
    return std::log(adev[k]) - slope * std::log(tau[k]);
  };
  if (best_len > 0) {
    double sum = 0;
    for (std::size_t k = best_lo; k <= best_lo + best_len; ++k) sum += coefficient(k);
    const double points = static_cast<double>(best_len + 1);
    t.value = std::exp(sum / points) * factor;
    t.tau_lo_s = tau[best_lo];
    t.tau_hi_s = tau[best_lo + best_len];
    t.points = static_cast<int>(best_len + 1);
    t.is_bound = false;
    return t;
  }
  std::size_t k = 0;
  for (std::size_t i = 1; i < n; ++i)
    if (coefficient(i) < coefficient(k)) k = i;
  t.value = std::exp(coefficient(k)) * factor;
  t.tau_lo_s = t.tau_hi_s = tau[k];
  t.points = 1;
  t.is_bound = true;
  return t;
}

// Each term read from its region with the modelled variance of the others taken away: near
// the ends of a region the neighbouring terms still add to the curve (N's region ends where
// the flat part begins), and a line through those points alone reads them as its own term.
// AVAR = 3 Q^2 / tau^2 + N^2 / tau + F^2 + K^2 tau / 3 + R^2 tau^2 / 2, F the flat part
// (flicker FM: 0.664 B) taken as the least of what the other terms leave; a few rounds, as
// each term's value moves the others'. Bounds stay as read.
void refine(std::span<const double> tau, std::span<const double> adev, NoiseParameters& p) {
  NoiseTerm* terms[] = {&p.quantisation_Q, &p.arw_N, &p.rrw_K, &p.rate_ramp_R};
  const auto basis = [](int t, double x) {  // adev^2 = value^2 * basis
    switch (t) {
      case 0:
        return 3 / (x * x);
      case 1:
        return 1 / x;
      case 2:
        return x / 3;
      default:
        return x * x / 2;
    }
  };
  double c2[4] = {0, 0, 0, 0};
  for (int t = 0; t < 4; ++t)
    if (!terms[t]->is_bound) c2[t] = terms[t]->value * terms[t]->value;
  const auto model = [&](double x, int without) {
    double v = 0;
    for (int t = 0; t < 4; ++t)
      if (t != without) v += c2[t] * basis(t, x);
    return v;
  };
  for (int round = 0; round < 4; ++round) {
    double floor2 = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < tau.size(); ++i)
      floor2 = std::min(floor2, std::max(0.0, adev[i] * adev[i] - model(tau[i], -1)));
    for (int t = 0; t < 4; ++t) {
      if (terms[t]->is_bound) continue;
      double sum = 0;
      int n = 0;
      for (std::size_t i = 0; i < tau.size(); ++i) {
        if (tau[i] < terms[t]->tau_lo_s || tau[i] > terms[t]->tau_hi_s) continue;
        const double rest = adev[i] * adev[i] - model(tau[i], t) - floor2;
        sum += std::max(rest, 0.0) / basis(t, tau[i]);
        ++n;
      }
      if (n > 0 && sum > 0) c2[t] = sum / n;
    }
  }
  for (int t = 0; t < 4; ++t)
    if (!terms[t]->is_bound) terms[t]->value = std::sqrt(c2[t]);
}

}  // namespace

NoiseParameters identify_noise(std::span<const double> tau_in, std::span<const double> adev_in) {
  NoiseParameters p;
  if (tau_in.size() != adev_in.size()) return p;
  // Only points with a positive, finite deviation have a slope (a constant output, such as
  // rest_level's at rest, has none).
  std::vector<double> tau_kept, adev_kept;
  for (std::size_t i = 0; i < tau_in.size(); ++i) {
    if (std::isfinite(adev_in[i]) && adev_in[i] > 0 && tau_in[i] > 0) {
      tau_kept.push_back(tau_in[i]);
      adev_kept.push_back(adev_in[i]);
    }
  }
  const std::span<const double> tau(tau_kept), adev(adev_kept);
  if (tau.empty()) return p;
  // Q: adev = sqrt(3) Q / tau; N: adev = N tau^-1/2; K: adev = K sqrt(tau / 3); R: adev =
  // R tau / sqrt(2) (IEEE Std 952-1997, annex C).
  // The terms dominate in this order along tau: a part of slope -1 after the -1/2 part, or of
  // +1/2 before it, is the scatter of a few clusters, not quantisation or rate random walk.
  const std::size_t end = tau.size() - 1;
  const auto index_of = [&](double t) {
    return static_cast<std::size_t>(std::find(tau.begin(), tau.end(), t) - tau.begin());
  };
  p.arw_N = read_term(tau, adev, -0.5, 1, 0, end);
  const bool has_n = !p.arw_N.is_bound;
  const std::size_t n_lo = has_n ? index_of(p.arw_N.tau_lo_s) : end;
  const std::size_t n_hi = has_n ? index_of(p.arw_N.tau_hi_s) : 0;
  p.quantisation_Q = read_term(tau, adev, -1, 1 / std::sqrt(3.0), 0, n_lo);
  p.rrw_K = read_term(tau, adev, 0.5, std::sqrt(3.0), n_hi, end);
  const std::size_t k_hi = p.rrw_K.is_bound ? n_hi : index_of(p.rrw_K.tau_hi_s);
  p.rate_ramp_R = read_term(tau, adev, 1, std::sqrt(2.0), k_hi, end);
  // B: the minimum over sqrt(2 ln 2 / pi) = 0.664. Where the curve still falls at its last
  // point (or has no flat part: no segment within 0.25 of slope 0 around the minimum), the
  // true floor lies lower or beyond: an upper bound.
  const std::size_t k =
      static_cast<std::size_t>(std::min_element(adev.begin(), adev.end()) - adev.begin());
  NoiseTerm& b = p.bias_instability_B;
  b.value = adev[k] / std::sqrt(2 * std::numbers::ln2 / std::numbers::pi);
  p.bias_instability_tau_s = tau[k];
  std::size_t lo = k, hi = k;
  while (lo > 0 && std::abs(segment_slope(tau, adev, lo - 1)) <= 0.25) --lo;
  while (hi + 1 < tau.size() && std::abs(segment_slope(tau, adev, hi)) <= 0.25) ++hi;
  b.tau_lo_s = tau[lo];
  b.tau_hi_s = tau[hi];
  b.points = static_cast<int>(hi - lo + 1);
  b.is_bound = k + 1 == tau.size() || hi == lo;
  refine(tau, adev, p);
  return p;
}

std::string rate_unit_name(RateUnit unit) {
  switch (unit) {
    case RateUnit::deg_per_s:
      return "deg/s";
    case RateUnit::rad_per_s:
      return "rad/s";
    case RateUnit::other:
      break;
  }
  return "native";
}

RateUnit rate_unit_named(std::string_view name) {
  const auto ends = [&](std::string_view e) {
    return name.size() >= e.size() && name.substr(name.size() - e.size()) == e;
  };
  if (name == "deg/s" || name == "dps" || ends("_dps")) return RateUnit::deg_per_s;
  if (name == "rad/s" || name == "rads" || ends("_rads")) return RateUnit::rad_per_s;
  return RateUnit::other;
}

double to_deg_per_s(RateUnit unit) {
  switch (unit) {
    case RateUnit::deg_per_s:
      return 1;
    case RateUnit::rad_per_s:
      return 180 / std::numbers::pi;
    case RateUnit::other:
      break;
  }
  return kNotANumber;
}

double arw_deg_per_sqrt_h(double n, RateUnit unit) {
  return n * to_deg_per_s(unit) * 60;
}
double arw_rad_per_s_sqrt_hz(double n, RateUnit unit) {
  return unit == RateUnit::rad_per_s ? n : n * to_deg_per_s(unit) * std::numbers::pi / 180;
}
double bias_deg_per_h(double b, RateUnit unit) {
  return b * to_deg_per_s(unit) * 3600;
}
double rrw_deg_per_h_sqrt_h(double k, RateUnit unit) {
  return k * to_deg_per_s(unit) * 3600 * 60;
}
double rrw_rad_per_s2_sqrt_hz(double k, RateUnit unit) {
  return unit == RateUnit::rad_per_s ? k : k * to_deg_per_s(unit) * std::numbers::pi / 180;
}

}  // namespace driftflow
