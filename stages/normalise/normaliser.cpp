#include <cmath>
#include <sstream>
#include <string>

#include <driftflow/error.hpp>
#include <driftflow/normaliser.hpp>

namespace driftflow {

Normaliser Normaliser::fit(std::span<const double> clipped_prior) {
  if (clipped_prior.empty()) throw Error("the normaliser needs a non-empty prior window");
  double lo = clipped_prior[0], hi = clipped_prior[0];
  for (std::size_t i = 0; i < clipped_prior.size(); ++i) {
    const double x = clipped_prior[i];
    if (!std::isfinite(x)) {
      throw Error("prior sample " + std::to_string(i) + " is not a finite number", i);
    }
    lo = x < lo ? x : lo;
    hi = x > hi ? x : hi;
  }
  if (!(hi > lo)) {
    std::ostringstream os;
    os.precision(17);
    os << "the prior window is constant (every sample is " << lo
       << "): a dead or saturated sensor; the normaliser needs max > min";
    throw Error(os.str());
  }
  return Normaliser(lo, hi);
}

}  // namespace driftflow
