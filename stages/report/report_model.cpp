#include "report/report_model.hpp"

#include <cmath>

#include <driftflow/akf_psr.hpp>
#include <driftflow/ar1_kalman.hpp>
#include <driftflow/phase_space.hpp>

#include "engine/table.hpp"

namespace driftflow::report {

namespace {

std::string status_text(const RunSummary& s) {
  switch (s.status) {
    case RunSummary::Status::complete:
      return "complete";
    case RunSummary::Status::interrupted:
      return "interrupted";
    case RunSummary::Status::failed:
      return "failed";
  }
  return "";
}

// What the std ratio can say on a lane. A rule that outputs the rest level at rest drives it
// towards 0 whatever the drift. On a prior that is near white (|phi| < 0.3 for its AR(1)
// coefficient: the one-step prediction explains under 9% of the variance) a Kalman filter
// mostly pulls each sample towards its prediction, so the ratio is about its gain and tells
// nothing of drift. "" when the lane has no AR(1) fit to read phi from.
// The lane branch's AR(1) fit (the baseline), or null when the run had no branch or it could
// not be fitted on this lane.
const Ar1Kalman* baseline_of(const LaneModel* m) {
  const LaneBranch* branch = m ? m->find<LaneBranch>() : nullptr;
  return branch ? branch->model->find<Ar1Kalman>() : nullptr;
}

std::string ratio_meaning(const LaneModel* m) {
  const AkfPsr* akf = m ? m->find<AkfPsr>() : nullptr;
  if (akf && akf->options().outputs_rest_level())
    return "rest level output at rest: the ratio says nothing of drift";
  double phi = kNaN;
  if (const Ar1Kalman* baseline = baseline_of(m)) {
    phi = baseline->fit().phi;
  } else if (m) {
    const auto it = m->figures.find("ar1_phi");
    if (it != m->figures.end()) phi = it->second;
  }
  if (std::isnan(phi)) return "";
  if (std::abs(phi) < 0.3) return "ratio ~ gain; drift not identifiable (phi " + fmt(phi, 2) + ")";
  return "correlated noise: read the Allan deviation at long cluster times (phi " + fmt(phi, 2) +
         ")";
}

LaneReport lane_report(const LaneAccumulator& a, const LaneModel* m, const RunInfo& run,
                       const RunSummary& summary, double seconds) {
  LaneReport r;
  r.account = &a;
  if (a.info.source < summary.faults.size()) r.faults = &summary.faults[a.info.source];
  if (a.info.source < run.sources.size()) r.scale = run.sources[a.info.source]->scale();
  r.raw_std = a.raw.std_dev();
  r.comp_std = a.comp.std_dev();
  r.ratio = r.comp_std / r.raw_std;
  const Ar1Kalman* baseline = baseline_of(m);
  r.has_baseline = baseline != nullptr;
  if (baseline) {
    r.ar1_std = a.base.std_dev();
    r.ar1_ratio = r.ar1_std / r.raw_std;
    r.ar1_phi = baseline->fit().phi;
    r.ar1_w = baseline->fit().w;
  }
  r.ratio_meaning = ratio_meaning(m);
  r.seconds = seconds;
  if (m) {
    r.has_model = true;
    if (const PhaseSpace* space = m->find<PhaseSpace>()) {
      if (space->tau) r.tau = space->tau;
      if (space->m) r.m = space->m;
      if (space->l) r.l = space->l;
    }
    const AkfPsr* akf = m->find<AkfPsr>();
    if (akf && akf->options().lets_motion_through()) {
      r.motion_samples = akf->motion_samples();
      r.motion_episodes = akf->motion_episodes();
    }
    r.figures = m->figures;
    r.warnings = m->warnings;
  }
  if (a.allan_raw) {
    r.allan_raw = a.allan_raw->result();
    r.allan_comp = a.allan_comp->result();
    r.has_allan = !r.allan_raw.tau_s.empty();
  }
  {
    // The lane's unit: the column's name says deg/s or rad/s (_dps, _rads) when no scale
    // changed it; else the column's unit, divided by the scale.
    const std::string& c = a.info.column;
    r.unit = r.scale == 1.0 ? rate_unit_named(c) : RateUnit::other;
    r.unit_text = r.unit != RateUnit::other ? rate_unit_name(r.unit)
                  : r.scale == 1.0          ? c
                                            : c + " / " + fmt(r.scale, 6);
  }
  return r;
}

}  // namespace

std::string term_text(const NoiseTerm& t) {
  if (!std::isfinite(t.value)) return "-";
  return (t.is_bound ? "<= " : "") + fmt(t.value);
}

std::string int_or_dash(const std::optional<int>& v) {
  return v ? std::to_string(*v) : "-";
}

RunReport make_run_report(const RunInfo& run, const RunSummary& summary,
                          const std::vector<LaneAccumulator>& lanes, bool by_column, bool baseline,
                          double zoom_seconds, const std::vector<std::string>& svg_names) {
  RunReport r;
  r.pipeline = run.pipeline;
  r.status = status_text(summary);
  r.error = summary.error;
  r.seconds = summary.seconds;
  r.n_min = run.n_min;
  r.stages = run.stages;
  r.plugins = run.plugins;
  r.lanes_of_source = run.lanes_of_source;
  r.by_column = by_column;
  r.baseline = baseline;
  r.zoom_seconds = zoom_seconds;
  for (std::size_t s = 0; s < run.sources.size(); ++s) {
    SourceReport o;
    o.device = run.sources[s]->device();
    o.where = run.sources[s]->where();
    o.rows_written = s < summary.rows_written.size() ? summary.rows_written[s] : 0;
    o.rows_read = s < summary.rows_read.size() ? summary.rows_read[s] : 0;
    if (s < summary.faults.size()) o.faults = &summary.faults[s];
    if (s < svg_names.size()) o.svg = svg_names[s];
    r.sources.push_back(std::move(o));
  }
  for (std::size_t L = 0; L < lanes.size(); ++L) {
    const LaneModel* m = L < summary.models.size() ? summary.models[L].get() : nullptr;
    const double seconds = L < summary.lane_seconds.size() ? summary.lane_seconds[L] : 0.0;
    r.lanes.push_back(lane_report(lanes[L], m, run, summary, seconds));
  }
  return r;
}

}  // namespace driftflow::report
