#include <cmath>
#include <string>

#include <driftflow/ar1_kalman.hpp>
#include <driftflow/error.hpp>

namespace driftflow {

Ar1Fit fit_ar1(std::span<const double> x) {
  const std::size_t n = x.size();
  if (n < 3) throw Error("an AR(1) fit needs at least 3 samples, got " + std::to_string(n));
  double sum = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(x[i])) {
      throw Error("sample " + std::to_string(i) + " is not a finite number", i);
    }
    sum += x[i];
  }
  Ar1Fit f;
  f.mean = sum / static_cast<double>(n);
  double ss = 0, num = 0, den = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double e = x[k] - f.mean;
    ss += e * e;
    if (k > 0) {
      const double e1 = x[k - 1] - f.mean;
      num += e * e1;
      den += e1 * e1;
    }
  }
  if (!(den > 0)) throw Error("an AR(1) fit needs a non-constant series");
  f.variance = ss / static_cast<double>(n - 1);
  f.phi = num / den;
  // Residuals e_k - phi e_{k-1}, k = 1..n-1, and their sample variance.
  double rsum = 0;
  for (std::size_t k = 1; k < n; ++k) rsum += (x[k] - f.mean) - f.phi * (x[k - 1] - f.mean);
  const double rmean = rsum / static_cast<double>(n - 1);
  double rss = 0;
  for (std::size_t k = 1; k < n; ++k) {
    const double r = (x[k] - f.mean) - f.phi * (x[k - 1] - f.mean) - rmean;
    rss += r * r;
  }
  f.w = rss / static_cast<double>(n - 2);
  return f;
}

Ar1Kalman::Ar1Kalman(const Ar1Fit& fit) : fit_(fit), x_(0), p_(fit.variance) {}

double Ar1Kalman::update(double x) {
  x_ = fit_.phi * x_;  // predict (eq. 30)
  p_ = fit_.phi * fit_.phi * p_ + fit_.w;
  const double k = p_ / (p_ + fit_.variance);  // update (eq. 31)
  x_ = x_ + k * ((x - fit_.mean) - x_);
  p_ = (1.0 - k) * p_;
  return x_ + fit_.mean;
}

double Ar1Kalman::predict_only() {
  x_ = fit_.phi * x_;
  p_ = fit_.phi * fit_.phi * p_ + fit_.w;
  return x_ + fit_.mean;
}

}  // namespace driftflow
