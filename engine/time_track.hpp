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
// Two faults would otherwise make every later stamp "not increasing", each counted:
// - one stamp far ahead (a garbled digit: 1049.99 among 49.9x): when the stamp after it is a
//   step of at most 2.5 periods from the stamp before it, and the step into it was a jump, it
//   is the fault (one stamp out of order, no longer a jump), and the sequence goes on;
// - a clock that restarts (a device reset, two logs joined): after kRestartSteps steady steps
//   (each more than 0, at most 1.5 periods) among stamps that are all before the reference,
//   the newest becomes the reference, and the run counts as one stamp out of order, its first.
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

// The samples a device sent while it, or its broker, was away `away_s` seconds, at `period`:
// what a source without stamps in its data counts as lost (SourceFaults::lost_samples).
inline std::uint64_t lost_while_away(double away_s, double period) {
  return period > 0 ? static_cast<std::uint64_t>(std::llround(away_s / period)) : 0;
}

class TimeTrack {
 public:
  static constexpr std::size_t kNominalSteps = 100;
  static constexpr std::size_t kFirstFaults = 10;
  static constexpr std::size_t kRestartSteps = 3;

  // `period`: a period known beforehand (a given rate), or NaN to take it from the stamps.
  explicit TimeTrack(double period = std::numeric_limits<double>::quiet_NaN()) : period_(period) {}

  // The stamp `t` (seconds; NaN when it could not be read) of the row on `line`.
  void stamp(double t, std::uint64_t line, SourceFaults& f) {
    if (!std::isfinite(t)) {
      ++f.time_unreadable;
      note(f, line);
      after_fault_ = true;
      run_ = 0;  // a restart's run is of consecutive stamps
      return;
    }
    const bool skip_step = after_fault_;
    after_fault_ = false;
    bool pushed = false, jump = false;
    std::uint64_t lost_in = 0;  // what the step into `t` lost, when it is a jump
    if (have_time_) {
      const double dt = t - last_;
      if (!(dt > 0)) {
        if (last_was_ahead(t, line, f)) return;
        ++f.time_backwards;
        const std::size_t noted = f.first_time_faults.size();
        note(f, line);
        if (restarted(t, f.first_time_faults.size() > noted, f)) return;
        after_fault_ = true;  // the next step, from the last good stamp, spans two
        return;               // the reference stays the last good stamp
      }
      if (skip_step) {
        // not measured
      } else if (steps_.size() < kNominalSteps) {
        steps_.push_back(dt);
        step_lines_.push_back(line);
        pushed = true;
        if (steps_.size() == kNominalSteps) {
          settle(f);  // counts this step too, if it is a jump
          pushed = false;
          jump = dt > 1.5 * period_;
          lost_in = jump ? missing(dt) : 0;
        }
      } else if (dt > 1.5 * period_) {
        ++f.time_jumps;
        note(f, line);
        jump = true;
        lost_in = missing(dt);
        lost_ += lost_in;
      }
    }
    // The reference moves on: the one before it is kept for the check of a stamp far ahead,
    // when the step into the new one was measured.
    have_prev_ = have_time_ && !skip_step;
    prev_ = last_;
    last_pushed_ = pushed;
    last_jump_ = jump;
    last_lost_ = lost_in;
    last_line_ = line;
    run_ = 0;
    have_time_ = true;
    last_ = t;
  }

  // The input ended: the period from the steps there were, if fewer than kNominalSteps, and
  // more of them than faulty stamps (stamps that give no steady sequence give no period,
  // rather than the median of a few steps among their faults).
  void finish(SourceFaults& f) {
    if (!settled_ && !steps_.empty() && f.time_backwards + f.time_unreadable < steps_.size())
      settle(f);
  }

  // The sample period in seconds; NaN until known.
  double period() const { return period_; }

  // Samples missing by the stamps: a jump of k periods counts k - 1 (SourceFaults::lost_samples).
  std::uint64_t lost() const { return lost_; }

 private:
  static void note(SourceFaults& f, std::uint64_t line) {
    if (f.first_time_faults.size() < kFirstFaults) f.first_time_faults.push_back(line);
  }

  // The period, or before it is known the median of the steps so far but the reference's own
  // (0 when there are none): what a step is measured against.
  double period_so_far() const {
    if (period_ > 0) return period_;
    const std::size_t n = steps_.size() - (last_pushed_ ? 1 : 0);
    if (n == 0) return 0;
    std::vector<double> s(steps_.begin(), steps_.begin() + static_cast<std::ptrdiff_t>(n));
    std::nth_element(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(s.size() / 2), s.end());
    return s[s.size() / 2];
  }

  // `t` is not after the reference: was the reference the stamp far ahead? If so it is counted
  // as the one stamp out of order in place of a jump, and `t` becomes the reference.
  bool last_was_ahead(double t, std::uint64_t line, SourceFaults& f) {
    if (!have_prev_ || !(t > prev_)) return false;
    const double p = period_so_far();
    const double into_last = last_ - prev_;
    if (!(p > 0) || !(into_last > 1.5 * p) || !(t - prev_ <= 2.5 * p)) return false;
    if (last_jump_) {
      --f.time_jumps;  // its line stays noted: it is still a fault, of the other kind
      lost_ -= last_lost_;
    } else {
      if (last_pushed_) {
        steps_.pop_back();
        step_lines_.pop_back();
      }
      note(f, last_line_);
    }
    ++f.time_backwards;
    have_prev_ = false;  // one stamp ahead at a time: the step prev_ -> t spans two periods
    last_pushed_ = last_jump_ = false;
    last_line_ = line;
    last_ = t;
    run_ = 0;
    return true;
  }

  // `t`, counted as not increasing (`noted`: its line too), after stamps that were not
  // increasing either: after kRestartSteps steady steps among them the clock has restarted, so
  // they are one fault, the first, and the clock goes on from `t`.
  bool restarted(double t, bool noted, SourceFaults& f) {
    const double p = period_so_far();
    const double step = t - run_last_;
    if (run_ > 0 && step > 0 && (!(p > 0) || step <= 1.5 * p)) {
      ++run_;
      run_notes_ += noted ? 1 : 0;  // the lines noted after the run's first, the last ones
    } else {
      run_ = 1;
      run_notes_ = 0;
    }
    run_last_ = t;
    if (run_ <= kRestartSteps) return false;
    f.time_backwards -= run_ - 1;
    f.first_time_faults.resize(f.first_time_faults.size() - run_notes_);
    have_prev_ = last_pushed_ = last_jump_ = false;
    run_ = 0;
    last_ = t;
    return true;
  }

  // The samples a jump of `dt` leaves out; a step no clock takes (1e30 s, once INT64_MAX
  // samples) counts at most 1e15.
  std::uint64_t missing(double dt) const {
    const double k = dt / period_;
    return k < 1e15 ? static_cast<std::uint64_t>(std::llround(k)) - 1
                    : std::uint64_t{1'000'000'000'000'000};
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
        lost_ += missing(steps_[i]);
      }
    }
  }

  double period_;
  bool have_time_ = false, settled_ = false, after_fault_ = false;
  double last_ = 0;  // the reference: the last good stamp
  // The stamp before the reference (when the step between them was measured), and whether that
  // step went into steps_ or was counted as a jump, for a reference found to be far ahead.
  bool have_prev_ = false, last_pushed_ = false, last_jump_ = false;
  double prev_ = 0;
  std::uint64_t last_lost_ = 0;  // what the step into the reference counted as lost
  std::uint64_t lost_ = 0;
  std::uint64_t last_line_ = 0;
  // The stamps not increasing in a row that step steadily among themselves (a restart's).
  std::size_t run_ = 0, run_notes_ = 0;
  double run_last_ = 0;
  std::vector<double> steps_;
  std::vector<std::uint64_t> step_lines_;
};

}  // namespace driftflow
