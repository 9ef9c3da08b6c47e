// AR(1) model fit and the paper's baseline AR(1) Kalman filter (paper eqs. 28-31; spec
// sections 5 and 7).
//
// Threading: fit_ar1() is a pure function. An Ar1Kalman is a small value owned by one lane and
// called from one thread at a time. Lifetime: plain values.
#pragma once

#include <span>

#include <driftflow/export.h>

DRIFTFLOW_API_BEGIN

namespace driftflow {

// Least-squares AR(1) fit of a series: e = x - mean, phi = sum e_k e_{k-1} / sum e_{k-1}^2,
// w = sample variance (N-1) of the residuals e_k - phi e_{k-1}, k = 1..N-1;
// variance = sample variance (N-1) of x.
struct Ar1Fit {
  double mean = 0;
  double phi = 0;
  double w = 0;
  double variance = 0;
};

// Throws driftflow::Error for fewer than 3 samples, a non-finite sample, or a constant series.
Ar1Fit fit_ar1(std::span<const double> x);

// Scalar Kalman filter on the AR(1) model x_k = phi x_{k-1} + w_k (eqs. 30-31), in input units:
// the state is the demeaned rate, q = w, r = the prior variance, x_0 = 0, p_0 = r. Each sample
// predicts (x = phi x, p = phi^2 p + q), then updates with the demeaned sample; the output adds
// the mean back. Fit on the raw prior (not clipped), as the paper's baseline does.
class Ar1Kalman {
 public:
  explicit Ar1Kalman(const Ar1Fit& fit);
  // Convenience: fit on the raw prior window.
  static Ar1Kalman from_prior(std::span<const double> raw_prior) {
    return Ar1Kalman(fit_ar1(raw_prior));
  }

  double update(double x);
  // A missing sample: predict only; returns the prediction (plus the mean).
  double predict_only();

  const Ar1Fit& fit() const { return fit_; }
  double q() const { return fit_.w; }
  double r() const { return fit_.variance; }

 private:
  Ar1Fit fit_;
  double x_ = 0;
  double p_ = 0;
};

}  // namespace driftflow

DRIFTFLOW_API_END
