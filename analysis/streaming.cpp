#include "analysis/streaming.hpp"

#include <cmath>
#include <limits>

namespace driftflow {

void RunningStats::add(double x) {
  ++n_;
  const double d = x - mean_;
  mean_ += d / static_cast<double>(n_);
  m2_ += d * (x - mean_);
}

double RunningStats::mean() const {
  return n_ ? mean_ : std::numeric_limits<double>::quiet_NaN();
}

double RunningStats::std_dev() const {
  return n_ > 1 ? std::sqrt(m2_ / static_cast<double>(n_ - 1))
                : std::numeric_limits<double>::quiet_NaN();
}

namespace {
constexpr std::uint64_t kFull = 32;      // below this every offset is used
constexpr std::uint64_t kMinRatio = 16;  // n / step at coarser levels
constexpr std::uint64_t kMaxCluster = std::uint64_t{1} << 40;
}  // namespace

StreamingAllan::StreamingAllan(double dt, int per_decade) : dt_(dt) {
  std::uint64_t last = 0;
  for (int j = 0;; ++j) {
    auto n = static_cast<std::uint64_t>(std::floor(std::pow(10.0, j / double(per_decade))));
    if (n > kMaxCluster) break;
    std::size_t level = 0;
    std::uint64_t step = 1;
    if (n >= kFull) {
      while (n / (step * 2) >= kMinRatio) step *= 2;
      n = (n + step / 2) / step * step;  // a multiple of its step
      while ((std::uint64_t{1} << level) < step) ++level;
    }
    if (n == last) continue;
    last = n;
    clusters_.push_back({n, level, 0.0, 0});
    while (levels_.size() <= level) {
      Level l;
      l.step = std::uint64_t{1} << levels_.size();
      levels_.push_back(l);
    }
  }
  // Each ring holds the last 2 n / step + 1 values of theta for the largest n of its level.
  for (const Cluster& c : clusters_) {
    Level& l = levels_[c.level];
    l.ring.resize(std::max<std::size_t>(l.ring.size(), 2 * (c.n / l.step) + 1));
  }
  push_theta(0.0);  // theta_0
}

void StreamingAllan::push_theta(double theta) {
  const std::uint64_t k = samples_;  // the index of this value of theta
  for (Level& l : levels_) {
    if (l.ring.empty() || k % l.step != 0) continue;
    l.ring[l.stored % l.ring.size()] = theta;
    ++l.stored;
  }
  for (Cluster& c : clusters_) {
    const Level& l = levels_[c.level];
    if (l.ring.empty() || k % l.step != 0) continue;
    const std::uint64_t back = c.n / l.step;  // n in ring slots
    if (l.stored < 2 * back + 1) continue;
    const std::size_t size = l.ring.size();
    const std::uint64_t at = l.stored - 1;
    const double a = l.ring[at % size];
    const double b = l.ring[(at - back) % size];
    const double d = l.ring[(at - 2 * back) % size];
    const double e = a - 2.0 * b + d;
    c.sum += e * e;
    ++c.terms;
  }
}

void StreamingAllan::add(double rate) {
  if (samples_ == 0) offset_ = rate;
  theta_ += rate - offset_;
  ++samples_;
  push_theta(theta_);
}

AllanDeviation StreamingAllan::result() const {
  AllanDeviation a;
  if (samples_ < 3 || !(dt_ > 0)) return a;
  a.samples = static_cast<std::size_t>(samples_);
  const std::uint64_t n_max = (samples_ - 1) / 2;
  for (const Cluster& c : clusters_) {
    if (c.n > n_max || c.terms == 0) continue;
    const double n = static_cast<double>(c.n);
    a.cluster.push_back(c.n);
    a.tau.push_back(n * dt_);
    a.adev.push_back(std::sqrt(c.sum / (2.0 * n * n * static_cast<double>(c.terms))));
  }
  return a;
}

void Envelope::add(double t, double x) {
  if (!std::isfinite(x)) return;
  if (out_.empty() || in_last_ == width_) {
    if (out_.size() == 2 * buckets_) {
      // Merge neighbours: half the buckets, twice as wide.
      for (std::size_t i = 0; i < buckets_; ++i) {
        Bucket m = out_[2 * i];
        m.lo = std::min(m.lo, out_[2 * i + 1].lo);
        m.hi = std::max(m.hi, out_[2 * i + 1].hi);
        out_[i] = m;
      }
      out_.resize(buckets_);
      width_ *= 2;
      in_last_ = width_;  // the last bucket is full: start a new one below
    }
    if (out_.empty() || in_last_ == width_) {
      out_.push_back({t, x, x});
      in_last_ = 1;
      return;
    }
  }
  Bucket& b = out_.back();
  b.lo = std::min(b.lo, x);
  b.hi = std::max(b.hi, x);
  ++in_last_;
}

}  // namespace driftflow
