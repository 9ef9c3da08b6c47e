#include <algorithm>
#include <cmath>

#include <driftflow/error.hpp>
#include <driftflow/rest_level.hpp>

namespace driftflow {

double RestLevel::arl(double k, double h, double shift) {
  // Siegmund (1985): ARL ~ (exp(-2 d b) + 2 d b - 1) / (2 d^2), d = shift - k, b = h + 1.166.
  const double d = shift - k, b = h + 1.166;
  if (std::abs(d) < 1e-9) return b * b;
  return (std::exp(-2 * d * b) + 2 * d * b - 1) / (2 * d * d);
}

RestLevel::RestLevel(std::span<const double> prior, const RestLevelOptions& o) {
  if (prior.empty()) throw Error("rest_level: an empty prior window");
  if (!(o.noise_var > 0)) throw Error("rest_level: the noise variance r must be positive");
  double sum = 0;
  for (double y : prior) sum += y;
  m0_ = bias_ = bias_at_pos_zero_ = bias_at_neg_zero_ = last_out_ =
      sum / static_cast<double>(prior.size());
  sigma_ = std::sqrt(o.noise_var);
  const double phi = std::clamp(o.phi, 0.0, 0.9);
  s_ = sigma_ * std::sqrt((1 + phi) / (1 - phi));
  const double min_shift = o.min_shift > 0 ? o.min_shift : 0.5 * s_;
  k_ = min_shift / (2 * s_);
  // h for the run length at rest: the ARL grows with h, so a bisection finds it.
  double lo = 0, hi = 1e4;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (arl(k_, mid, 0) < o.arl0 ? lo : hi) = mid;
  }
  h_ = hi;
  gate_ = o.gate;
  pass_gate_ = o.pass_gate;
  memory_ = std::max(100.0, static_cast<double>(prior.size()));
  window_.assign(static_cast<std::size_t>(std::ceil(9 / (k_ * k_))), 0.0);
}

double RestLevel::update(double z) {
  const double e = z - bias_;
  // The window of the last W inputs, for the test of rest.
  if (window_n_ == window_.size()) {
    window_sum_ -= window_[window_next_];
  } else {
    ++window_n_;
  }
  window_[window_next_] = z;
  window_sum_ += z;
  window_next_ = (window_next_ + 1) % window_.size();
  const bool beyond = e * e > gate_ * sigma_ * sigma_;
  if (!moving_) {
    s_pos_ = std::max(0.0, s_pos_ + e / s_ - k_);
    s_neg_ = std::max(0.0, s_neg_ - e / s_ - k_);
    if (beyond || s_pos_ > h_ || s_neg_ > h_) {
      // The samples since the alarming sum last left zero are the motion's onset: the bias
      // goes back to what it was then, untouched by them.
      // A sample beyond the gate is judged by its sign, as the sum on its side would be.
      const bool up = beyond ? e > 0 : s_pos_ > h_;
      bias_ = up ? bias_at_pos_zero_ : bias_at_neg_zero_;
      moving_ = true;
      ++motion_episodes_;
      since_motion_ = 0;
    } else {
      // At rest: the bias follows the input, and the output is the rest level.
      bias_ += e / memory_;
      if (s_pos_ == 0) bias_at_pos_zero_ = bias_;
      if (s_neg_ == 0) bias_at_neg_zero_ = bias_;
      last_out_ = e * e > pass_gate_ * sigma_ * sigma_ ? z - (bias_ - m0_) : m0_;
      return last_out_;
    }
  }
  // Moving: at rest again once a whole window since the last sample beyond the gate is at the
  // bias level.
  since_motion_ = beyond ? 0 : since_motion_ + 1;
  if (since_motion_ >= window_.size() && window_n_ == window_.size() &&
      std::abs(window_sum_ / static_cast<double>(window_n_) - bias_) <= k_ * s_) {
    moving_ = false;
    s_pos_ = s_neg_ = 0;
    last_out_ = m0_;
    return last_out_;
  }
  ++motion_samples_;
  last_out_ = z - (bias_ - m0_);
  return last_out_;
}

double RestLevel::missing() {
  if (moving_) ++motion_samples_;
  return last_out_;
}

}  // namespace driftflow
