// The motion harness: real resting noise plus known motion, so the truth is known, and the
// figures that say whether a compensator lets motion through and still compensates at rest.
// Internal to the library and the tool (`driftflow motion`), used by the tests and
// docs/MOTION.md.
//
// A scenario is a true rate (deg/s) per sample after the prior window, with the motions
// marked. The input of a run is noise + truth, where the noise is a static recording in deg/s
// (its prior window first, so the compensator fits on real rest). Definitions, with b the mean
// of the prior window (the bias, spec section 8), e = output - b, dt = 1 / rate:
//   rmse:       sqrt(mean (e - truth)^2) over the samples where the truth is not 0, for the
//               output and for the raw input
//   angle:      sum e dt from the start of a turn to 1 s after its end (or to the next motion,
//               if sooner), against the true angle (100 |angle - true| / |true| %); the extra
//               second catches any lag
//   rest ratio: std(output) / std(raw) over the rest samples before the first motion and at
//               least 2 s after any motion
//   resume:     the time from the end of a motion to the first output that is not the input
//               (compensation has resumed)
//   recovery:   the time from the end of a motion to the first t at which the std of e over
//               [t, t + 1 s] is at most 10% above its value over the rest before the first
//               motion
//
// Threading: plain functions over values; safe from any thread.
#pragma once

#include <limits>
#include <span>
#include <string>
#include <vector>

#include <driftflow/compensator.hpp>
#include <driftflow/export.h>

DRIFTFLOW_INTERNAL_BEGIN

namespace driftflow::motion {

struct Motion {
  std::string kind;   // "turn", "step", "sine"
  std::size_t begin;  // first sample (after the prior window)
  std::size_t end;    // one past the last
  double angle = 0;   // the true angle of the motion, deg (0 for whole sine periods)
};

struct Scenario {
  std::string name;
  std::vector<double> truth;  // deg/s, one per sample after the prior window
  std::vector<Motion> motions;
};

// The standard set at `rate` Hz, each fitting in `samples` samples after the prior: single
// 90-degree turns (raised-cosine rate) at peak rates 10, 20, 50, 100 and 200 deg/s;
// back-and-forth turns; a rate step; sinusoids at 0.2, 0.5, 1, 2 and 5 Hz. Each starts with
// 5 s of rest and ends with at least 12 s of it. Scenarios longer than `samples` are left out.
std::vector<Scenario> standard_scenarios(double rate, std::size_t samples);

// Signal retention: slow rates near the noise level, which a per-sample gate cannot see, at
// `rate` Hz with `sigma` the std of the prior (deg/s). Constant rates of 0.5, 1, 2, 4 and 20
// sigma for 5,000 samples, then the same rates negative (the k-th constant and the (k+5)-th are
// one rate with either sign: the noise's own wander over a segment adds to one what it takes
// from the other, so the mean of the two measures the rule); a ramp from 0 to 4 sigma over 20 s;
// sinusoids of 1 and 4 sigma at 0.01 Hz (one period), 0.1 Hz (two) and 1 Hz (ten). Each starts
// with 5 s of rest and ends with 12 s of it; those longer than `samples` are left out.
std::vector<Scenario> retention_scenarios(double rate, double sigma, std::size_t samples);

// The angle a user integrates, against truth: about `seconds` (default 10 minutes) of rest
// periods of 10 to 60 s alternating with motions, in turn: a turn of 30 to 180 deg at a peak of
// 10 to 200 deg/s (raised cosine), a slow constant rate of 1 to 4 sigma for 10 to 30 s, a
// sinusoid of 5 to 30 deg/s at 0.2 to 2 Hz (2 to 10 whole periods), and a slow sinusoid of 1 to
// 4 sigma at 0.02 to 0.1 Hz (one period); signs alternate. Drawn from a fixed seed by a
// generator the C++ standard defines (std::mt19937), each draw in an order the code fixes, so
// the scenario is the same everywhere, whatever the compiler. It begins and ends with rest.
Scenario mixed_scenario(double rate, double sigma, double seconds = 600);

// `x` made `n` long for a scenario longer than the recording: the recording, then copies of it
// alternately reversed and forward (x, reversed x without its last sample, ...), so that the
// noise has no jump where the copies meet. Its bias wander then comes back instead of growing:
// on a short recording the mixed scenario's drift is the recording's, not 10 minutes' worth.
std::vector<double> extend_by_mirroring(std::span<const double> x, std::size_t n);

// The integrated angle's error against truth: E(k) = sum_{j <= k} (out[j] - bias - truth[j]) dt
// over the scenario (out without its prior window, one value per truth sample).
struct AngleError {
  double final_deg = 0;  // E at the end
  double rms_deg = 0;    // sqrt(mean E(k)^2) over the scenario
  double max_deg = 0;    // max |E(k)|
};
// `running`, when given, receives E(k) for every k.
AngleError angle_error(std::span<const double> out, const Scenario& s, double bias, double rate,
                       std::vector<double>* running = nullptr);

// The output of a compensator on the noise alone (no motion added), for retention: what the
// output would have been without the added rate. `samples` after the prior window. `alarms`,
// when given, receives what its rule judged as motion there: false alarms, as nothing moved
// (zeros for a rule that does not judge).
struct FalseAlarms {
  std::uint64_t episodes = 0, samples = 0;
};
std::vector<double> output_on_rest(std::span<const double> noise, const CompensatorOptions& o,
                                   std::size_t samples, FalseAlarms* alarms = nullptr);

struct Result {
  std::string scenario;
  double rmse_raw = 0, rmse_comp = 0;  // deg/s, over the motion
  double angle_error_pct = 0;          // the largest over the scenario's turns and steps; 0 if none
  double rest_ratio = 0;               // std(output) / std(raw), rest after recovery
  double recovery_s = 0;               // the largest over the scenario's motions
  double resume_s = 0;                 // end of a motion to the first sample not passed through
  double peak_ratio = 0;               // max |e| / max |truth| during the motions
  std::uint64_t motion_samples = 0;    // judged as motion by the filter (adaptive: motion)
  // With an output on rest given (output_on_rest()), over [the first motion's start, the last
  // one's end + 2 s): sum(out - out_rest) / sum(truth), the share of the added angle kept; for
  // a sinusoid, whose integral is 0, the share of its amplitude kept, sum((out - out_rest)
  // truth) / sum(truth^2) over its periods. NaN without an output on rest.
  double retention = std::numeric_limits<double>::quiet_NaN();
  // A reference: sum(raw - prior mean) / sum(truth) over the same samples (a sinusoid: as
  // above), what removing the prior's mean from the raw rate keeps. How far it is from 100% is
  // how far the resting noise's own mean over the segment is from the prior's: a bias that
  // wandered, which a rule that estimates the bias before the onset cannot know (one that
  // tracks it may come closer, or not).
  double retention_ideal = std::numeric_limits<double>::quiet_NaN();
  // std(output) / std(raw) over the rest before the first motion, and from 2 s after the last.
  double rest_ratio_before = 0, rest_ratio_after = 0;
  // From the first motion's start to the first sample the filter judges as motion (s); NaN
  // when it judges none in the motion (or has no rule that judges).
  double detect_s = std::numeric_limits<double>::quiet_NaN();
};

// `o` with tau and m as the C-C method chooses them on noise[0, n_min), when `o` leaves them to
// it (else `o` itself). Every run of the harness pushes the same prior window first, and a
// Compensator given the chosen tau and m computes what one that chose them computes, bit for
// bit: the C-C stage only chooses them. So one estimate serves every scenario of a setting,
// where each run fitted it again (the command's twelve scenarios by three settings fitted the
// same window 36 times; under AddressSanitizer a fit takes seconds). A prior the method cannot
// use returns `o`, so that the run itself meets the error, as it did.
CompensatorOptions with_phase_space(std::span<const double> noise, const CompensatorOptions& o);

// Runs one scenario: noise[0, n_min) is the prior, noise[n_min + k] + truth[k] the input.
// `output`, when given, receives the whole output (prior included). Throws driftflow::Error
// when the noise is shorter than n_min + the scenario.
Result evaluate(const Scenario& s, std::span<const double> noise, const CompensatorOptions& o,
                double rate, std::vector<double>* output = nullptr,
                std::span<const double> out_rest = {});

}  // namespace driftflow::motion

DRIFTFLOW_INTERNAL_END
