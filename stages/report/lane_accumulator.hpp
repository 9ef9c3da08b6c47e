// What the report keeps of one lane while a run goes on: counts, running statistics of the raw,
// compensated and baseline outputs, the streaming Allan deviations, the integrated angles, the
// plots' envelopes and close-up. Internal to the report sink (report_sink.cpp), which feeds it
// every row the writer hands it; LaneReport (report_model.hpp) is made from it at the end.
//
// The AR(1) baseline is not run here: the engine runs it as the lane's branch (the report sink
// asks for it, StageType::lane_branch) and each Sample brings its output.
//
// Threading: one thread at a time (the sink's). Lifetime: a plain value.
#pragma once

#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include <driftflow/allan.hpp>
#include <driftflow/pipeline.hpp>

#include "analysis/streaming.hpp"

namespace driftflow::report {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct LaneAccumulator {
  // One row of the lane: its sample, the row's index in the source, the chunk's time stamp
  // (NaN where none could be read) and sample period, and the lane's model (null before its
  // prior completes). `zoom_seconds`: the close-up's length.
  void add(const Sample& s, std::uint64_t row, double stamp, double period, const LaneModel* model,
           double zoom_seconds);

  // The bounds of the Allan analyses, set before the first row: the source's rows when known
  // (a file's line count), and the largest cluster time (0: kMaxClusterSamples samples), so
  // that a lane's memory stays bounded whatever the input's length.
  static constexpr double kMaxClusterSamples = 100000;  // octaves to 65,536: 2 x 4 MiB
  std::uint64_t expected_rows = 0;
  double allan_max_tau_s = 0;

  LaneInfo info;
  double dt = kNaN;
  std::uint64_t rows = 0, prior = 0, held = 0, skipped = 0, missing = 0;
  RunningStats raw, comp, base, prior_stats;
  std::optional<AllanAnalysis> allan_raw, allan_comp;  // the exact estimator, adev only
  double angle_raw = 0, angle_comp = 0, last_raw = kNaN, last_comp = kNaN;
  Envelope env_raw, env_comp;
  std::vector<double> zt, zraw, zcomp, zbase;  // the close-up after the prior window
  std::size_t zoom_samples = 500;
  std::uint64_t evaluated = 0;
  double last_t = kNaN;  // the time of the row before
};

}  // namespace driftflow::report
