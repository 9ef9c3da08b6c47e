// Min-max normaliser (paper eq. 7; spec section 2): maps the clipped prior onto [-1, 1].
//
// Threading: immutable after fit(); const methods are safe from any thread.
// Lifetime: a small value type.
#pragma once

#include <span>

#include <driftflow/export.h>

DRIFTFLOW_API_BEGIN

namespace driftflow {

class Normaliser {
 public:
  // lo, hi = min and max of the clipped prior. Throws driftflow::Error when the prior is empty,
  // holds a non-finite value, or is constant (hi == lo: a dead or saturated sensor), because the
  // map would divide by zero.
  static Normaliser fit(std::span<const double> clipped_prior);

  double lo() const { return lo_; }
  double hi() const { return hi_; }

  // y = 2 (x - lo) / (hi - lo) - 1 (eq. 7). Later samples use the same lo, hi and may leave
  // [-1, 1]. The expression order is the spec's, so results match other faithful copies bit for
  // bit.
  double forward(double x) const { return 2.0 * (x - lo_) / (hi_ - lo_) - 1.0; }
  // The inverse map, back to the input's units.
  double inverse(double y) const { return (y + 1.0) * (hi_ - lo_) / 2.0 + lo_; }
  // Scale of one normalised unit in input units, for variances: var_x = var_y * scale^2.
  double scale() const { return (hi_ - lo_) / 2.0; }

 private:
  Normaliser(double lo, double hi) : lo_(lo), hi_(hi) {}
  double lo_, hi_;
};

}  // namespace driftflow

DRIFTFLOW_API_END
