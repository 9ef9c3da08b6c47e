// Figures of a series computed as it streams past, in memory that does not grow with its
// length: mean and standard deviation, the overlapping Allan deviation, and a min/max envelope
// for plots. Internal to the library (the report sink).
//
// Threading: each object belongs to one thread. Lifetime: plain values.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <driftflow/metrics.hpp>

namespace driftflow {

// Mean and sample standard deviation (N-1) by Welford's update.
class RunningStats {
 public:
  void add(double x);
  std::uint64_t count() const { return n_; }
  double mean() const;
  double std_dev() const;  // NaN for fewer than 2 values

 private:
  std::uint64_t n_ = 0;
  double mean_ = 0, m2_ = 0;
};

// The overlapping Allan deviation of a rate sampled every dt seconds, at log-spaced cluster
// sizes (per_decade to a decade), in bounded memory. With theta the integrated rate, the
// estimate at cluster size n averages (theta_{k+2n} - 2 theta_{k+n} + theta_k)^2 over the
// offsets k, as allan_deviation() does. For n < 32 every offset is used, so the result is that
// of allan_deviation(); for larger n, theta is kept only at every s-th sample, s a power of two
// with 16 <= n/s < 32 (n is rounded to a multiple of s), and the offsets are multiples of s:
// the estimator stays overlapping with a step of at most n/16, so its variance is within a few
// per cent of the fully overlapping one, and memory is about 65 values per power of two.
class StreamingAllan {
 public:
  explicit StreamingAllan(double dt, int per_decade = 10);
  void add(double rate);
  std::uint64_t count() const { return samples_; }
  // Cluster sizes with n <= (N - 1) / 2, as allan_deviation().
  AllanDeviation result() const;

 private:
  struct Level {
    std::uint64_t step = 1;    // theta kept at multiples of it
    std::vector<double> ring;  // the last values of theta at those indices
    std::uint64_t stored = 0;  // values pushed into the ring
  };
  struct Cluster {
    std::uint64_t n = 1;  // samples per cluster, a multiple of its level's step
    std::size_t level = 0;
    double sum = 0;  // sum of squared second differences (theta in units of dt)
    std::uint64_t terms = 0;
  };
  void push_theta(double theta);
  double dt_;
  std::vector<Level> levels_;
  std::vector<Cluster> clusters_;
  std::uint64_t samples_ = 0;  // rates added; theta has samples_ + 1 values
  double theta_ = 0;
  double offset_ = 0;  // the first rate, subtracted to keep theta small
};

// The minimum and maximum of a series over at most `2 * buckets` consecutive buckets: when
// they are full, neighbours merge and the bucket width doubles.
class Envelope {
 public:
  explicit Envelope(std::size_t buckets = 1024) : buckets_(buckets) {}
  void add(double t, double x);
  struct Bucket {
    double t = 0;  // time of its first sample
    double lo = 0, hi = 0;
  };
  const std::vector<Bucket>& buckets() const { return out_; }

 private:
  std::size_t buckets_;
  std::uint64_t width_ = 1, in_last_ = 0;
  std::vector<Bucket> out_;
};

}  // namespace driftflow
