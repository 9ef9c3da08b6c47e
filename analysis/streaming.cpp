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
