// How results are judged (spec section 8): the paper's standard deviation, and the companions
// gyro engineers use: the overlapping Allan deviation with the angle random walk and the bias
// instability read from it, and the angle integrated from a bias-removed rate.
//
// Threading: pure functions of their inputs; safe from any thread. Lifetime: results are plain
// values that own their memory.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

#include <driftflow/export.h>

DRIFTFLOW_API_BEGIN

namespace driftflow {

// Arithmetic mean; NaN for an empty series.
double mean(std::span<const double> x);
// Sample standard deviation with N-1 in the denominator (the paper's figure); NaN for N < 2.
double sample_std(std::span<const double> x);

struct AllanDeviation {
  std::vector<double> tau;           // cluster times, s
  std::vector<double> adev;          // overlapping Allan deviation, in the rate's units
  std::vector<std::size_t> cluster;  // cluster sizes n (tau = n dt)
  std::size_t samples = 0;           // N, the length of the series
};

// angle_random_walk() and bias_instability() read only cluster sizes with at least this many
// clusters in the series (N / n >= 20): beyond, an estimate rests on so few clusters that its
// relative error passes 16% and a noisy point would be taken for the -1/2 slope or the minimum.
inline constexpr double kMinClusters = 20;

// Overlapping Allan deviation of a rate series sampled every `dt` seconds (IEEE Std 952-1997,
// annex C): with the angle theta_k = dt sum_{i<k} rate_i, k = 0..N,
//   sigma^2(n dt) = sum_{k=0}^{N-2n} (theta_{k+2n} - 2 theta_{k+n} + theta_k)^2
//                   / (2 (n dt)^2 (N - 2n + 1)),
// at cluster sizes n = 1..floor((N-1)/2) spaced `per_decade` to a decade (duplicates dropped).
// The series is demeaned first, which leaves sigma unchanged and keeps the sums exact enough.
AllanDeviation allan_deviation(std::span<const double> rate, double dt, int per_decade = 10);

// Angle random walk: the value at tau = 1 s of the slope -1/2 line through the point where the
// log-log slope of the curve is closest to -1/2 (among well-estimated points, kMinClusters). In the
// rate's units times s^(1/2) (deg/s input gives deg/sqrt(s); times 60 for deg/sqrt(h)). NaN for
// fewer than 2 points.
double angle_random_walk(const AllanDeviation& a);

// Bias instability: the minimum of the curve (among well-estimated points, kMinClusters)
// divided by sqrt(2 ln 2 / pi) = 0.664 (the flat part of the bias-instability noise), in the
// rate's units. NaN for an empty curve.
double bias_instability(const AllanDeviation& a);

// The angle of a bias-removed rate by the trapezoid rule over the time stamps t (s):
// theta_0 = 0, theta_k = theta_{k-1} + (rate_k + rate_{k-1} - 2 bias) (t_k - t_{k-1}) / 2.
// rate and t have the same length. In the rate's units times s.
std::vector<double> integrate_angle(std::span<const double> rate, std::span<const double> t,
                                    double bias);
// The same with a constant step dt.
std::vector<double> integrate_angle(std::span<const double> rate, double dt, double bias);

}  // namespace driftflow

DRIFTFLOW_API_END
