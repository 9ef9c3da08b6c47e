// MedianDespike: a causal median-of-window spike remover (a one-sided Hampel filter) for the
// glitches of serial links: a dropped byte or a mis-framed line turns one sample into a value
// far from its neighbours.
//
// With x_k the input and W_k = {x_{k-w+1}, ..., x_k} the last w inputs (fewer at the start),
//   med_k = median(W_k)                              (the mean of the two middle values for even n)
//   y_k   = med_k   when |x_k - med_k| > threshold * sigma
//   y_k   = x_k     otherwise
// where sigma is a robust noise scale fitted once on the prior window,
//   sigma = 1.4826 * median(|x_i - median(x)|)       (MAD; 1.4826 makes it the std of normal noise)
// falling back to the prior's sample standard deviation when the MAD is 0 (coarsely quantised
// data). The window holds the inputs, not the outputs, as in Hampel's filter; a spike therefore
// moves med_k only a little, and it is replaced as long as fewer than half of W_k are spikes.
// A burst of more than (w - 1) / 2 consecutive spikes passes: that is a step, not a glitch.
// Using only past samples adds no delay, which a streaming compensator needs.
//
// Depends on the C++ standard library only. Threading: one instance per lane, called from one
// thread at a time. Lifetime: owns its window.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace despike {

class MedianDespike {
 public:
  // window: w >= 3 samples; threshold: in units of sigma, > 0.
  MedianDespike(int window, double threshold);

  // Fits sigma on the prior window. Throws std::invalid_argument when it has fewer than 3
  // values or is constant (no scale to measure spikes against).
  void fit(std::span<const double> prior);
  double sigma() const { return sigma_; }

  // One sample; returns it, or the window's median when it is a spike. A non-finite sample
  // passes unchanged and is not entered into the window.
  double step(double x);
  std::uint64_t replaced() const { return replaced_; }

  // Forgets the window (not sigma).
  void reset();

 private:
  std::size_t window_;
  double threshold_;
  double sigma_ = 0;
  std::vector<double> ring_;     // the last inputs, oldest overwritten
  std::vector<double> scratch_;  // for the median; sized once
  std::size_t next_ = 0, count_ = 0;
  std::uint64_t replaced_ = 0;
};

// The median of values (copied); the mean of the two middle ones for an even count.
double median(std::vector<double> values);

}  // namespace despike
