// report.json: the run, its sources and each lane's figures (docs/PIPELINES.md, "report").
#include <cmath>

#include <nlohmann/json.hpp>

#include "analysis/allan_output.hpp"
#include "report/report_model.hpp"

namespace driftflow::report {

namespace {

nlohmann::json num(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

template <class T>
nlohmann::json or_null(const std::optional<T>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json();
}

nlohmann::json faults_json(const SourceFaults& f) {
  nlohmann::json o;
  o["blank_lines"] = f.blank_lines;
  o["comment_lines"] = f.comment_lines;
  o["time_backwards"] = f.time_backwards;
  o["time_jumps"] = f.time_jumps;
  o["time_unreadable"] = f.time_unreadable;
  o["first_time_faults"] = f.first_time_faults;
  o["garbage_lines"] = f.garbage_lines;
  o["dropped_lines"] = f.dropped_lines;
  o["reopens"] = f.reopens;
  o["away_s"] = f.away_s;
  o["reconnects"] = f.reconnects;
  o["lost_samples"] = f.lost_samples;
  o["overflow"] = f.overflow;
  o["other_topics"] = f.other_topics;
  o["truncated"] = f.truncated;
  return o;
}

nlohmann::json lane_json(const LaneReport& r) {
  const LaneAccumulator& a = *r.account;
  nlohmann::json o;
  o["lane"] = a.info.name;
  o["device"] = a.info.device;
  o["column"] = a.info.column;
  // The unit of every figure here: the lane's, the column's divided by its source's scale
  // (the csv sink writes <column>_comp in the column's own unit).
  o["scale"] = r.scale;
  o["unit"] = r.scale == 1.0 ? "the column's"
                             : "the column's divided by scale; the csv's _comp is in the column's";
  o["n_rows"] = a.rows;
  o["n_prior"] = a.prior;
  o["n_evaluated"] = a.evaluated;
  o["n_held"] = a.held;
  o["n_skipped"] = a.skipped;
  o["n_missing"] = a.missing;
  // Passed through as motion: counted among n_evaluated, their output is the measurement.
  o["motion_samples"] = or_null(r.motion_samples);
  o["motion_episodes"] = or_null(r.motion_episodes);
  if (r.faults && a.info.index < r.faults->lanes.size()) {
    o["bad_rows"] = r.faults->lanes[a.info.index].bad_rows;
    o["first_bad_rows"] = r.faults->lanes[a.info.index].first_bad;
  }
  if (r.faults) {  // the lane's time stamps are its source's
    o["time_backwards"] = r.faults->time_backwards;
    o["time_jumps"] = r.faults->time_jumps;
    o["time_unreadable"] = r.faults->time_unreadable;
  }
  o["raw_std"] = num(r.raw_std);
  o["comp_std"] = num(r.comp_std);
  o["ratio"] = num(r.ratio);
  if (!r.ratio_meaning.empty()) o["ratio_meaning"] = r.ratio_meaning;
  o["ar1_std"] = num(r.ar1_std);
  o["ar1_ratio"] = num(r.ar1_ratio);
  if (r.has_baseline) {
    o["ar1_phi"] = r.ar1_phi;
    o["ar1_w"] = r.ar1_w;
  }
  const auto figure = [&](const char* key) {
    const auto it = r.figures.find(key);
    return it == r.figures.end() ? nlohmann::json() : num(it->second);
  };
  o["tau"] = or_null(r.tau);
  o["m"] = or_null(r.m);
  o["l"] = or_null(r.l);
  o["q"] = figure("q");
  o["r"] = figure("r");
  o["tau_w"] = figure("tau_w");
  o["m_unclamped"] = figure("m_unclamped");
  o["t_max"] = figure("t_max");  // the C-C range used: given, or derived from the prior
  o["clipped_in_prior"] = figure("clipped");
  // Every figure the lane's stages published, plugins' included, under their own names.
  nlohmann::json figs = nlohmann::json::object();
  for (const auto& [key, value] : r.figures) figs[key] = num(value);
  o["figures"] = figs;
  o["warnings"] = r.warnings;
  o["seconds"] = r.seconds;
  if (r.has_allan) {
    nlohmann::json al;
    const allan_output::Column raw{"raw", r.unit, r.unit_text, r.allan_raw},
        comp{"comp", r.unit, r.unit_text, r.allan_comp};
    const nlohmann::json jr = allan_output::to_json(raw), jc = allan_output::to_json(comp);
    al["dt_s"] = a.dt;
    al["unit"] = r.unit_text;
    al["tau_s"] = jr["tau_s"];
    al["clusters"] = jr["clusters"];
    for (const char* k : {"adev", "adev_lo", "adev_hi"}) {
      al[std::string("raw_") + k] = jr[k];
      al[std::string("comp_") + k] = jc[k];
    }
    al["raw_arw"] = num(r.allan_raw.noise.arw_N.value);
    al["comp_arw"] = num(r.allan_comp.noise.arw_N.value);
    al["raw_bias_instability"] = num(r.allan_raw.noise.bias_instability_B.value);
    al["comp_bias_instability"] = num(r.allan_comp.noise.bias_instability_B.value);
    al["raw_noise"] = jr["noise"];
    al["comp_noise"] = jc["noise"];
    al["raw_angle_end"] = num(a.angle_raw);
    al["comp_angle_end"] = num(a.angle_comp);
    al["units"] =
        "adev and bias instability in the lane's units; arw in units * s^0.5; angles in "
        "units * s, integrated after the prior window with the prior mean as bias; the noise "
        "terms as in docs/ALLAN.md";
    o["allan"] = al;
  } else {
    o["allan"] = nullptr;
  }
  return o;
}

}  // namespace

nlohmann::json render_json(const RunReport& r) {
  const nlohmann::json error = r.error.empty() ? nlohmann::json() : nlohmann::json(r.error);
  if (r.by_column) {
    // One object per column of the one source, the layout of `driftflow filter --report`.
    nlohmann::json j = nlohmann::json::object();
    for (const LaneReport& lane : r.lanes) {
      nlohmann::json o = lane_json(lane);
      o["status"] = r.status;
      o["error"] = error;
      if (!r.sources.empty() && r.sources[0].faults) {
        o["faults"] = faults_json(*r.sources[0].faults);
        o["truncated"] = r.sources[0].faults->truncated;
      }
      j[lane.account->info.column] = o;
    }
    return j;
  }
  nlohmann::json j;
  j["pipeline"] = r.pipeline;
  j["status"] = r.status;
  j["error"] = error;
  j["seconds"] = r.seconds;
  j["n_min"] = r.n_min;
  j["stages"] = r.stages;
  j["plugins"] = r.plugins;
  j["sources"] = nlohmann::json::array();
  for (const SourceReport& s : r.sources) {
    nlohmann::json o;
    o["device"] = s.device;
    o["input"] = s.where;
    // Rows that passed every stage and reached the sinks.
    o["rows"] = s.rows_written;
    // Rows the source gave; more than "rows" only for a run that stopped or failed before it
    // wrote them all.
    o["rows_read"] = s.rows_read;
    if (s.faults) o["faults"] = faults_json(*s.faults);
    j["sources"].push_back(o);
  }
  // Each source's lanes in their order (the "lanes" object is keyed by name).
  for (std::size_t s = 0; s < r.sources.size() && s < r.lanes_of_source.size(); ++s) {
    nlohmann::json names = nlohmann::json::array();
    for (const std::size_t k : r.lanes_of_source[s]) {
      if (k < r.lanes.size()) names.push_back(r.lanes[k].account->info.name);
    }
    j["sources"][s]["lanes"] = names;
  }
  j["lanes"] = nlohmann::json::object();
  for (const LaneReport& lane : r.lanes) j["lanes"][lane.account->info.name] = lane_json(lane);
  return j;
}

}  // namespace driftflow::report
