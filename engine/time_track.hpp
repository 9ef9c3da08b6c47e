// The time stamps of one source: the faults among them and the sample period they give.
//
// Shared by the file source (a time column) and the serial source (a device's stamp in each
// line). The period is the median of the first kNominalSteps steps (a median, so that a few
// jumps or a burst among them do not move it); a step longer than 1.5 periods is a jump.
//
// Each fault is counted once: steps are measured from the last good stamp, a stamp that does not
// increase does not become the reference, and the step after an unreadable or a backward stamp
// (two sample periods from the last good one) is not measured.
//
// Threading: one source's thread; no shared state. Lifetime: the source's.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <driftflow/pipeline.hpp>

namespace driftflow {

class TimeTrack {
 public:
  static constexpr std::size_t kNominalSteps = 100;
  static constexpr std::size_t kFirstFaults = 10;

  // `period`: a period known beforehand (a given rate), or NaN to take it from the stamps.
  explicit TimeTrack(double period = std::numeric_limits<double>::quiet_NaN()) : period_(period) {}

  // The stamp `t` (seconds; NaN when it could not be read) of the row on `line`.
  void stamp(double t, std::uint64_t line, SourceFaults& f) {
    if (!std::isfinite(t)) {
      ++f.time_unreadable;
      note(f, line);
      after_fault_ = true;
      return;
    }
    const bool skip_step = after_fault_;
    after_fault_ = false;
    if (have_time_) {
      const double dt = t - last_;
      if (!(dt > 0)) {
        ++f.time_backwards;
        note(f, line);
        after_fault_ = true;  // the next step, from the last good stamp, spans two
        return;               // the reference stays the last good stamp
      }
      if (skip_step) {
        // not measured
      } else if (steps_.size() < kNominalSteps) {
        steps_.push_back(dt);
        step_lines_.push_back(line);
        if (steps_.size() == kNominalSteps) settle(f);
      } else if (dt > 1.5 * period_) {
        ++f.time_jumps;
        note(f, line);
      }
    }
    have_time_ = true;
    last_ = t;
  }

  // The input ended: the period from the steps there were, if fewer than kNominalSteps, and
  // more of them than faulty stamps (one stamp far ahead of the rest leaves one step of it and
  // every later stamp "backwards": no period, rather than that step's).
  void finish(SourceFaults& f) {
    if (!settled_ && !steps_.empty() && f.time_backwards + f.time_unreadable < steps_.size())
      settle(f);
  }

  // The sample period in seconds; NaN until known.
  double period() const { return period_; }

 private:
  static void note(SourceFaults& f, std::uint64_t line) {
    if (f.first_time_faults.size() < kFirstFaults) f.first_time_faults.push_back(line);
  }

  // The jumps among the first steps are counted once the period is known.
  void settle(SourceFaults& f) {
    settled_ = true;
    std::vector<double> s = steps_;
    std::nth_element(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(s.size() / 2), s.end());
    if (!(period_ > 0)) period_ = s[s.size() / 2];
    for (std::size_t i = 0; i < steps_.size(); ++i) {
      if (steps_[i] > 1.5 * period_) {
        ++f.time_jumps;
        note(f, step_lines_[i]);
      }
    }
  }

  double period_;
  bool have_time_ = false, settled_ = false, after_fault_ = false;
  double last_ = 0;
  std::vector<double> steps_;
  std::vector<std::uint64_t> step_lines_;
};

}  // namespace driftflow
