// Which values a lane's filter can take, decided where the values are read, and what a source
// does with the ones it cannot (its bad_rows), so that each source handles and counts them the
// same way. Internal to the sources (the file source, the Python package's array source).
//
// Threading: one SampleGuard and one BadRowPolicy per source, used by its reading thread only.
// Lifetime: plain values.
#pragma once

#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include <driftflow/params.hpp>
#include <driftflow/pipeline.hpp>

#include "engine/table.hpp"
#include "engine/text.hpp"

namespace driftflow {

// The limit, a parameter of every built-in source.
inline constexpr ParamSpec max_excursion_param{
    .name = "max_excursion",
    .type = ParamType::real,
    .unit = "prior half-ranges",
    .min = 10,
    .max = 1e12,
    .default_value = 1e6,
    .doc =
        "a value this many half-ranges of the prior window from its middle is a bad row: no "
        "gyro reads that far from its resting noise"};

// A value is refused when it is not finite after dividing by the source's scale, or, after the
// prior window, when it lies more than `max_excursion` half-ranges of the lane's prior window
// from the prior's middle. No gyro reads that far from its resting noise: the full scale of a
// MEMS gyro is some 1e3 to 1e5 times the half-range of its resting noise, and the default limit
// is 1e6. A value beyond it (a garbled 1e10 on a serial link) would enter the filter's store of
// phase points, and the filter's local fits would amplify it until the outputs overflowed
// (docs/RELIABILITY.md).
class SampleGuard {
 public:
  SampleGuard(std::size_t lanes, double max_excursion)
      : max_excursion_(max_excursion),
        lo_(lanes, std::numeric_limits<double>::infinity()),
        hi_(lanes, -std::numeric_limits<double>::infinity()) {}

  // A value of the prior window: it widens the lane's range.
  void prior(std::size_t lane, double v) {
    if (v < lo_[lane]) lo_[lane] = v;
    if (v > hi_[lane]) hi_[lane] = v;
  }

  // Whether lane `lane` can take the scaled value `v`: cheap, for every sample. `after_prior`:
  // the prior window is complete.
  bool takes(std::size_t lane, double v, bool after_prior) const {
    if (!std::isfinite(v)) return false;
    if (!after_prior || !(hi_[lane] > lo_[lane])) return true;
    return std::fabs(v - 0.5 * (hi_[lane] + lo_[lane])) <=
           max_excursion_ * 0.5 * (hi_[lane] - lo_[lane]);
  }

  // Why lane `lane` cannot take the scaled value `v` (read as `cell` and divided by `scale`),
  // for the message of a value takes() refused.
  std::string why_not(std::size_t lane, double v, std::string_view cell, double scale) const {
    if (!std::isfinite(v)) {
      return excerpt(cell) + " divided by the scale " + fmt(scale, 6) + " is not a finite number";
    }
    const double half = 0.5 * (hi_[lane] - lo_[lane]), mid = 0.5 * (hi_[lane] + lo_[lane]);
    return excerpt(cell) + " is " + fmt(std::fabs(v - mid) / half, 3) +
           " half-ranges of the prior window from its middle, more than max_excursion " +
           fmt(max_excursion_, 3) + ": no reading of this sensor";
  }

 private:
  double max_excursion_;
  std::vector<double> lo_, hi_;
};

// The choices of a source's bad_rows, in the order of their declaration (file_params::bad_rows).
enum class BadRows { hold, skip, predict, fail };

// A bad value after the prior window, as bad_rows takes it (fail is the caller's: it stops
// the run with the row's place), and the count of the rows that held one.
class BadRowPolicy {
 public:
  static constexpr std::size_t kFirstFaults = 10;  // the rows named in the report, at most

  BadRowPolicy(std::size_t lanes, BadRows policy) : policy_(policy), last_good_(lanes, 0.0) {}
  BadRows policy() const { return policy_; }

  // Sample `s` of lane `k` is bad: hold repeats the lane's last good value (flagged), predict
  // leaves it for the filter to predict (NaN, missing), skip leaves it out of the lane.
  void replace(std::size_t k, Sample& s) const {
    if (policy_ == BadRows::hold) {
      s.raw = s.value = last_good_[k];
      s.flags = Sample::held;
    } else {
      s.raw = s.value = std::numeric_limits<double>::quiet_NaN();
      s.flags = policy_ == BadRows::predict ? Sample::missing : Sample::skipped;
    }
  }

  // A row taken, one sample a lane: a good sample is its lane's last good value, a bad one is
  // counted with `where` (the row's line in its file, or its index).
  void taken(const std::vector<Sample>& row, std::uint64_t where, SourceFaults& f) {
    for (std::size_t k = 0; k < row.size(); ++k) {
      if (row[k].flags == 0) {
        last_good_[k] = row[k].raw;
      } else {
        ++f.lanes[k].bad_rows;
        if (f.lanes[k].first_bad.size() < kFirstFaults) f.lanes[k].first_bad.push_back(where);
      }
    }
  }

 private:
  BadRows policy_;
  std::vector<double> last_good_;
};

}  // namespace driftflow
