// The C-C estimate of one column's prior window as `driftflow estimate` makes it, apart from the
// command that reads the column: the 3-sigma clip and the [-1, 1] normalisation (spec steps 1
// and 2), then CcEstimate (steps 3 to 6); and its JSON object, the contract of `estimate
// --json`. The tool and the Python package's estimate() both call it, so that the two give the
// same figures under the same keys. Internal to the library.
//
// Threading: estimate_prior() runs the statistics on oneTBB tasks in the caller's arena, with
// at most `threads` threads when it is positive. Lifetime: plain values.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <driftflow/cc_estimate.hpp>
#include <driftflow/export.h>
#include <driftflow/normaliser.hpp>
#include <driftflow/outlier_clip.hpp>

DRIFTFLOW_INTERNAL_BEGIN

namespace driftflow {

struct PriorEstimate {
  CcOptions options;
  double k_sigma = 3;
  std::size_t clipped = 0;  // prior samples the clip moved
  double clip_lower = 0, clip_upper = 0;
  double norm_lo = 0, norm_hi = 0;  // the clipped prior's range, mapped onto [-1, 1]
  CcResult cc;
  double seconds = 0;  // in the statistics
  int threads = 0;     // they ran on
};

// `prior`: the raw prior window. Throws driftflow::Error, its message starting with `where`
// (", prior window: "), for a prior the normaliser or the C-C method cannot use.
PriorEstimate estimate_prior(std::vector<double> prior, const CcOptions& options, double k_sigma,
                             int threads, const std::string& where);

// The object `driftflow estimate --json` prints, without its "file" and "column".
nlohmann::json to_json(const PriorEstimate& e);

// How the options are spelt in messages: as the tool's flags ("--t-max") or as keyword
// arguments ("t_max").
enum class Spelling { flags, keywords };

// t_max for `n_min` samples: the one given, checked (one that leaves fewer than
// CcEstimate::kMinSubseriesPoints points per subseries is an ArgumentError saying what to
// change), or else the default, lowered to what n_min allows with `note` saying so ("" when
// the default fits).
int t_max_for(int n_min, std::optional<int> given, Spelling spelling, std::string& note);

}  // namespace driftflow

DRIFTFLOW_INTERNAL_END
