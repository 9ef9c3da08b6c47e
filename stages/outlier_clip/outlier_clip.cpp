#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <driftflow/error.hpp>
#include <driftflow/outlier_clip.hpp>

#include "engine/table.hpp"

namespace driftflow {

namespace {

// The prior's spread by a measure that one cell cannot move: its interquartile range, or where
// more than half of the window is one value (a quantised gyro at rest), its smallest step from
// the median. 0 for a constant window.
double robust_spread(std::span<const double> prior, double& median) {
  std::vector<double> v(prior.begin(), prior.end());
  const auto at = [&v](std::size_t k) {
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
    return v[k];
  };
  median = at(v.size() / 2);
  const double iqr = at(3 * v.size() / 4) - at(v.size() / 4);
  if (iqr > 0) return iqr;
  double step = 0;
  for (double x : prior) {
    const double d = std::fabs(x - median);
    if (d > 0 && (step == 0 || d < step)) step = d;
  }
  return step;
}

}  // namespace

void check_prior_cells(std::span<const double> prior) {
  double median = 0;
  const double spread = robust_spread(prior, median);
  if (!(spread > 0)) return;
  for (std::size_t i = 0; i < prior.size(); ++i) {
    const double away = std::fabs(prior[i] - median) / spread;
    if (away > kPriorCellLimit) {
      throw Error("prior sample " + std::to_string(i) + " is " + fmt(prior[i], 6) + ", " +
                      fmt(away, 3) +
                      " times the window's interquartile range from its median: no reading of "
                      "this sensor (a corrupt cell?); the 3-sigma clip cannot take it, as it "
                      "would widen the band to it",
                  i);
    }
  }
}

OutlierClip OutlierClip::fit(std::span<const double> prior, const OutlierClipOptions& options) {
  check_param(outlier_clip_params::k_sigma, options.k_sigma);
  if (prior.size() < 2) {
    throw Error("the outlier clip needs at least 2 prior samples, got " +
                std::to_string(prior.size()));
  }
  double sum = 0;
  for (std::size_t i = 0; i < prior.size(); ++i) {
    if (!std::isfinite(prior[i])) {
      throw Error("prior sample " + std::to_string(i) + " is not a finite number", i);
    }
    sum += prior[i];
  }
  check_prior_cells(prior);
  const double n = static_cast<double>(prior.size());
  OutlierClip c;
  c.mean_ = sum / n;
  double ss = 0;
  for (double x : prior) ss += (x - c.mean_) * (x - c.mean_);
  c.std_ = std::sqrt(ss / (n - 1.0));  // eq. 5: N-1 in the denominator
  if (!std::isfinite(c.std_)) {        // values within the limit above, of magnitude near 1e154
    throw Error("the prior window's standard deviation overflows (its values are near " +
                fmt(c.mean_, 3) + "): rescale the input");
  }
  c.lower_ = c.mean_ - options.k_sigma * c.std_;
  c.upper_ = c.mean_ + options.k_sigma * c.std_;
  c.apply_ = options.apply;
  return c;
}

std::size_t OutlierClip::clamp_prior(std::span<double> prior) const {
  std::size_t moved = 0;
  for (double& x : prior) {
    const double c = clamp(x);
    moved += (c != x);
    x = c;
  }
  return moved;
}

}  // namespace driftflow
