#include "median_despike.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace despike {

namespace {

// The median of v[0..n), reordering it.
double median_in_place(double* v, std::size_t n) {
  const std::size_t h = n / 2;
  std::nth_element(v, v + h, v + n);
  const double upper = v[h];
  if (n % 2 == 1) return upper;
  const double lower = *std::max_element(v, v + h);
  return lower + (upper - lower) / 2;
}

}  // namespace

double median(std::vector<double> values) {
  if (values.empty()) throw std::invalid_argument("median of no values");
  return median_in_place(values.data(), values.size());
}

MedianDespike::MedianDespike(int window, double threshold)
    : window_(static_cast<std::size_t>(window)), threshold_(threshold) {
  if (window < 3) throw std::invalid_argument("window must be at least 3 samples");
  if (!(threshold > 0)) throw std::invalid_argument("threshold must be positive");
  ring_.assign(window_, 0.0);
  scratch_.assign(window_, 0.0);
}

void MedianDespike::fit(std::span<const double> prior) {
  if (prior.size() < 3) throw std::invalid_argument("the prior window has fewer than 3 values");
  std::vector<double> v(prior.begin(), prior.end());
  const double med = median(v);
  for (double& x : v) x = std::abs(x - med);
  sigma_ = 1.4826 * median(v);
  if (sigma_ == 0) {
    // More than half the prior sits on one value: measure spikes against the standard
    // deviation instead.
    double mean = 0;
    for (double x : prior) mean += x;
    mean /= static_cast<double>(prior.size());
    double ss = 0;
    for (double x : prior) ss += (x - mean) * (x - mean);
    sigma_ = std::sqrt(ss / static_cast<double>(prior.size() - 1));
  }
  if (!(sigma_ > 0) || !std::isfinite(sigma_))
    throw std::invalid_argument("the prior window is constant: no noise scale to find spikes by");
}

double MedianDespike::step(double x) {
  if (!std::isfinite(x)) return x;
  ring_[next_] = x;
  next_ = (next_ + 1) % window_;
  count_ = std::min(count_ + 1, window_);
  // Until three samples are in, there is no median that a spike cannot move.
  if (count_ < 3) return x;
  std::copy(ring_.begin(), ring_.begin() + static_cast<std::ptrdiff_t>(count_), scratch_.begin());
  const double med = median_in_place(scratch_.data(), count_);
  if (std::abs(x - med) > threshold_ * sigma_) {
    ++replaced_;
    return med;
  }
  return x;
}

void MedianDespike::reset() {
  next_ = 0;
  count_ = 0;
}

}  // namespace despike
