#include <cmath>
#include <string>

#include <driftflow/error.hpp>
#include <driftflow/outlier_clip.hpp>

namespace driftflow {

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
  const double n = static_cast<double>(prior.size());
  OutlierClip c;
  c.mean_ = sum / n;
  double ss = 0;
  for (double x : prior) ss += (x - c.mean_) * (x - c.mean_);
  c.std_ = std::sqrt(ss / (n - 1.0));  // eq. 5: N-1 in the denominator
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
