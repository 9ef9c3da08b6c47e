// The report of a run as a value: per lane every figure the report gives, worked out once from
// what the sink kept (LaneAccumulator) and the lane's model; each renderer (report_json.cpp,
// report_markdown.cpp, report_text.cpp, report_svg.cpp) is a function of it alone, as Arrow
// Acero keeps an algorithm apart from its node. Internal to the report sink.
//
// Threading: plain values and pure functions. Lifetime: a RunReport refers to the accounts,
// the run's sources and the summary it was made from (`account`, `sources`, `faults`), which
// must outlive it.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include <driftflow/allan.hpp>
#include <driftflow/metrics.hpp>
#include <driftflow/pipeline.hpp>

#include "report/lane_accumulator.hpp"

namespace driftflow::report {

struct LaneReport {
  const LaneAccumulator* account = nullptr;  // counts, envelopes and close-up (for the plots)
  const SourceFaults* faults = nullptr;      // its source's, when known
  double scale = 1;  // of its source: the lane's unit is the column's / scale
  double raw_std = kNaN, comp_std = kNaN, ratio = kNaN;
  bool has_baseline = false;
  double ar1_std = kNaN, ar1_ratio = kNaN, ar1_phi = kNaN, ar1_w = kNaN;
  std::string ratio_meaning;  // what the std ratio can say here; "" when unknown
  // From the lane's model; absent before its prior completed (or 0 there: not estimated).
  std::optional<int> tau, m, l;
  // The samples its rule judged as motion and the episodes; absent for a rule that does not
  // judge.
  std::optional<std::uint64_t> motion_samples, motion_episodes;
  std::map<std::string, double> figures;  // every figure its stages published
  bool has_model = false;
  std::vector<std::string> warnings;
  double seconds = 0;  // in its stages
  // The Allan figures, when the sample period was known after the prior window.
  bool has_allan = false;
  AllanResult allan_raw, allan_comp;  // the exact overlapping estimator, and the noise terms
  RateUnit unit = RateUnit::other;    // of the lane's rates, where its column's name says it
  std::string unit_text;              // "deg/s", "rad/s", or the column's name (and scale)
};

// A noise term as the tables show it: "1.23", "<= 1.23" for a bound, "-" when there is none.
std::string term_text(const NoiseTerm& t);

struct SourceReport {
  std::string device, where;
  std::uint64_t rows_written = 0, rows_read = 0;
  const SourceFaults* faults = nullptr;  // null when the summary has none for it
  std::string svg;                       // its plot's file name, "" without one
};

struct RunReport {
  std::string pipeline, status, error;  // status: complete, interrupted or failed
  double seconds = 0;
  std::size_t n_min = 0;
  std::vector<std::string> stages, plugins;
  std::vector<SourceReport> sources;
  std::vector<LaneReport> lanes;
  std::vector<std::vector<std::size_t>> lanes_of_source;
  bool by_column = false;  // one object per column (`layout: columns`), names by column
  bool baseline = true;    // the AR(1) baseline was run
  double zoom_seconds = 5;
};

// `svg_name(s)`: the plot's file name of source s, "" without plots.
RunReport make_run_report(const RunInfo& run, const RunSummary& summary,
                          const std::vector<LaneAccumulator>& lanes, bool by_column, bool baseline,
                          double zoom_seconds, const std::vector<std::string>& svg_names);

// A lane's name as the report shows it: its column under `layout: columns`.
inline const std::string& shown_name(const RunReport& r, const LaneReport& l) {
  return r.by_column ? l.account->info.column : l.account->info.name;
}
// An integer of the model as the tables show it: "-" when absent.
std::string int_or_dash(const std::optional<int>& v);

nlohmann::json render_json(const RunReport& r);
std::string render_markdown(const RunReport& r);
std::string render_text(const RunReport& r);
std::string render_svg(const RunReport& r, std::size_t source);

}  // namespace driftflow::report
