// Figures of a series computed as it streams past, in memory that does not grow with its
// length: mean and standard deviation, and a min/max envelope for plots (the Allan deviation
// is AllanAnalysis, allan.hpp). Internal to the library (the report sink).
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
