// adaptive: rest_level, a rule that keeps every rotation it can detect and outputs the rest
// level at rest (docs/MOTION.md, "The default: adaptive rest_level"). Normalised units, per lane.
//
// A gyro at rest measures its bias plus noise; the best estimate of a constant rate there is the
// bias itself, not a smoothed copy of the noise. So at rest the output is the prior's mean m0
// (the bias the user knows), while the rule tracks the bias b in-run; while the lane is judged
// moving the output is the measurement with the in-run drift taken out, z - (b - m0).
//
// Motion is judged by two tests on e = z - b, in units of the prior's noise:
//   a sample beyond the gate (e^2 > gate r): a fast motion, at once;
//   a two-sided CUSUM on e (Page 1954): S+ = max(0, S+ + e/s - k), S- = max(0, S- - e/s - k),
//   motion when either exceeds h. It sees a persistent offset that no single sample shows:
//   k = min_shift / (2 s), half the smallest rate (the akf's min_rate, normalised) that counts as
//   rotation, and h from k for an average run length at rest of arl0 samples per side (Siegmund's
//   approximation). s is the long-run std of the noise, sqrt(r (1 + phi) / (1 - phi)) with phi the
//   prior's AR(1) coefficient (0 <= phi <= 0.9), so that correlated noise does not look like a
//   rate; the default min_shift is s / 2, so k = 1/4 and the window W below is 144 samples on any
//   noise. arl0 is 10^6: that is the run length on noise the AR(1) model describes; real gyro noise
//   has more power at low frequencies than that model, and its false alarms are more frequent
//   (docs/MOTION.md gives them as measured).
// A sample at rest beyond the pass gate (e^2 > pass_gate r, 3 sigma) is output as measured, the
// drift removed, without judging the lane moving: the first samples of a turn are then not lost
// at the rest level (the RMSE during a turn stays within 5% of the raw one), at the cost of
// the 0.27% of resting samples that white noise puts beyond 3 sigma.
// The lane rests again when the last W = ceil((3 / k)^2) inputs are all inside the gate and their
// mean is within k s of b (the mean's own std is k s / 3). At rest, b follows z with the memory
// of the prior window's length (at least 100 samples): in-run bias drift slower than that is
// re-estimated in every rest period. When the CUSUM raises the alarm, b goes back to its value
// when that side's sum (for a sample beyond the gate, the side of its sign) was last 0: the
// samples since are the motion's onset, not bias.
//
// From the gyro alone a bias that drifts and a slow rotation look alike: min_rate says which is
// which. A persistent offset of at least min_rate is rotation (kept); slower changes at rest are
// followed as bias (removed).
//
// Threading: one lane's, from one thread at a time. Lifetime: owns its state; copyable.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <driftflow/export.h>

DRIFTFLOW_API_BEGIN

namespace driftflow {

struct RestLevelOptions {
  double noise_var =
      0;           // the measurement noise variance of the normalised prior, the akf's r (> 0)
  double phi = 0;  // the prior's AR(1) coefficient
  double min_shift = 0;  // the akf's min_rate, normalised; 0: half the long-run std s
  double gate = 16;      // the per-sample gate, in variances (16 = 4 sigma)
  double pass_gate = 9;  // at rest, a sample beyond this (in variances) is output as measured
  double arl0 = 1e6;     // the CUSUM's average run length at rest, per side (samples)
};

class RestLevel {
 public:
  // `prior`: the normalised prior window. Throws driftflow::Error for r <= 0 or an empty prior.
  RestLevel(std::span<const double> prior, const RestLevelOptions& o);

  double update(double z);
  // A missing measurement: the rest level at rest, the last output while moving.
  double missing();

  bool moving() const { return moving_; }
  std::uint64_t motion_samples() const { return motion_samples_; }
  std::uint64_t motion_episodes() const { return motion_episodes_; }
  double bias() const { return bias_; }  // the in-run bias estimate (normalised)
  double k() const { return k_; }        // the CUSUM's reference, in long-run stds
  double h() const { return h_; }        // its threshold
  std::size_t window() const { return window_.size(); }

  // Siegmund's approximation of a one-sided CUSUM's average run length with reference k and
  // threshold h (both in stds) on unit normal noise with mean `shift`.
  static double arl(double k, double h, double shift);

 private:
  double m0_ = 0, bias_ = 0, s_ = 1, sigma_ = 1, k_ = 0.25, h_ = 10, gate_ = 16, pass_gate_ = 9;
  double memory_ = 100;
  double s_pos_ = 0, s_neg_ = 0;
  double bias_at_pos_zero_ = 0, bias_at_neg_zero_ = 0;
  bool moving_ = false;
  double last_out_ = 0;
  std::vector<double> window_;  // the last W inputs, a ring
  std::size_t window_n_ = 0, window_next_ = 0, since_motion_ = 0;
  double window_sum_ = 0;
  std::uint64_t motion_samples_ = 0, motion_episodes_ = 0;
};

}  // namespace driftflow

DRIFTFLOW_API_END
