#include "report/report_merge.hpp"

#include <deque>
#include <limits>

#include <nlohmann/json.hpp>

#include <driftflow/error.hpp>

#include "report/report_model.hpp"

namespace driftflow {

namespace {

using nlohmann::json;

double number(const json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>()
                                          : std::numeric_limits<double>::quiet_NaN();
}

std::optional<int> integer(const json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number()) return std::nullopt;
  return it->get<int>();
}

NoiseTerm term(const json& noise, const char* key) {
  NoiseTerm t;
  const auto it = noise.find(key);
  if (it == noise.end() || !it->is_object()) return t;
  t.value = number(*it, "value");
  t.is_bound = it->value("is_bound", true);
  return t;
}

SourceFaults faults_of(const json& f) {
  SourceFaults o;
  if (!f.is_object()) return o;
  o.blank_lines = f.value("blank_lines", std::uint64_t{0});
  o.comment_lines = f.value("comment_lines", std::uint64_t{0});
  o.time_backwards = f.value("time_backwards", std::uint64_t{0});
  o.time_jumps = f.value("time_jumps", std::uint64_t{0});
  o.time_unreadable = f.value("time_unreadable", std::uint64_t{0});
  o.first_time_faults = f.value("first_time_faults", std::vector<std::uint64_t>{});
  o.garbage_lines = f.value("garbage_lines", std::uint64_t{0});
  o.dropped_lines = f.value("dropped_lines", std::uint64_t{0});
  o.reopens = f.value("reopens", std::uint64_t{0});
  o.away_s = f.value("away_s", 0.0);
  o.reconnects = f.value("reconnects", std::uint64_t{0});
  o.lost_samples = f.value("lost_samples", std::uint64_t{0});
  o.overflow = f.value("overflow", std::uint64_t{0});
  o.other_topics = f.value("other_topics", std::uint64_t{0});
  o.truncated = f.value("truncated", false);
  return o;
}

// The RunReport that render_markdown() reads, from a pipeline's report.json, and what it points
// at.
struct ReportFromJson {
  report::RunReport run;
  std::deque<report::LaneAccumulator> accounts;
  std::deque<SourceFaults> faults;
};

void lane_from_json(ReportFromJson& out, const json& l, const SourceFaults* faults) {
  report::LaneAccumulator& a = out.accounts.emplace_back();
  a.info.name = l.value("lane", "");
  a.info.device = l.value("device", "");
  a.info.column = l.value("column", "");
  a.evaluated = l.value("n_evaluated", std::uint64_t{0});
  report::LaneReport r;
  r.account = &a;
  r.faults = faults;
  r.scale = l.value("scale", 1.0);
  r.raw_std = number(l, "raw_std");
  r.comp_std = number(l, "comp_std");
  r.ratio = number(l, "ratio");
  r.ratio_meaning = l.value("ratio_meaning", "");
  r.has_baseline = l.contains("ar1_phi");
  r.ar1_std = number(l, "ar1_std");
  r.ar1_ratio = number(l, "ar1_ratio");
  r.tau = integer(l, "tau");
  r.m = integer(l, "m");
  r.l = integer(l, "l");
  if (const auto ms = integer(l, "motion_samples")) r.motion_samples = *ms;
  r.warnings = l.value("warnings", std::vector<std::string>{});
  const auto al = l.find("allan");
  r.has_allan = al != l.end() && al->is_object();
  if (r.has_allan) {
    a.dt = number(*al, "dt_s");
    a.angle_raw = number(*al, "raw_angle_end");
    a.angle_comp = number(*al, "comp_angle_end");
    for (auto [side, result] :
         {std::pair{"raw_noise", &r.allan_raw}, {"comp_noise", &r.allan_comp}}) {
      const json& noise = al->value(side, json::object());
      result->noise.arw_N = term(noise, "arw_N");
      result->noise.bias_instability_B = term(noise, "bias_instability_B");
      result->noise.rrw_K = term(noise, "rrw_K");
    }
  }
  out.run.lanes.push_back(std::move(r));
}

ReportFromJson from_json(const json& j, const std::vector<std::string>& svg_names) {
  ReportFromJson out;
  report::RunReport& r = out.run;
  r.pipeline = j.value("pipeline", "");
  r.status = j.value("status", "");
  if (j.contains("error") && j["error"].is_string()) r.error = j["error"].get<std::string>();
  r.seconds = j.value("seconds", 0.0);
  r.n_min = j.value("n_min", std::size_t{0});
  r.stages = j.value("stages", std::vector<std::string>{});
  r.plugins = j.value("plugins", std::vector<std::string>{});
  const json& lanes = j.at("lanes");
  std::size_t s = 0;
  for (const json& src : j.at("sources")) {
    SourceFaults& f = out.faults.emplace_back(faults_of(src.value("faults", json())));
    report::SourceReport o;
    o.device = src.value("device", "");
    o.where = src.value("input", "");
    o.rows_written = src.value("rows", std::uint64_t{0});
    o.rows_read = src.value("rows_read", std::uint64_t{0});
    o.faults = src.contains("faults") ? &f : nullptr;
    if (s < svg_names.size()) o.svg = svg_names[s];
    // The source's lanes in their order; each lane's bad rows are its source's faults.
    for (const json& name : src.value("lanes", json::array())) {
      const json& l = lanes.at(name.get<std::string>());
      LaneFaults lf;
      lf.bad_rows = l.value("bad_rows", std::uint64_t{0});
      f.lanes.push_back(lf);
      lane_from_json(out, l, o.faults);
    }
    r.sources.push_back(std::move(o));
    ++s;
  }
  return out;
}

}  // namespace

MergedReport merge_reports(const std::vector<std::string>& parts,
                           const std::vector<std::string>& errors,
                           const std::vector<std::string>& svg_names, double seconds) {
  json merged;
  merged["sources"] = json::array();
  merged["lanes"] = json::object();
  std::string status = "complete";
  std::vector<std::string> messages = errors;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    json p;
    try {
      p = json::parse(parts[i]);
    } catch (const json::exception& e) {
      throw Error("report part " + std::to_string(i) + " is not JSON: " + e.what());
    }
    if (!p.is_object() || !p.contains("sources") || !p.contains("lanes")) {
      throw Error("report part " + std::to_string(i) + " is not a pipeline's report.json");
    }
    if (i == 0) {
      for (const char* k : {"pipeline", "n_min", "stages", "plugins"}) merged[k] = p[k];
    }
    const std::string st = p.value("status", "complete");
    if (st == "failed" || (st == "interrupted" && status == "complete")) status = st;
    if (p.contains("error") && p["error"].is_string()) messages.push_back(p["error"]);
    for (const json& src : p["sources"]) merged["sources"].push_back(src);
    for (const auto& [name, lane] : p["lanes"].items()) {
      if (merged["lanes"].contains(name)) {
        throw Error("two parts of the run have a lane " + name + ": devices must be unique");
      }
      merged["lanes"][name] = lane;
    }
  }
  if (!errors.empty()) status = "failed";
  merged["status"] = status;
  std::string error;
  for (const std::string& m : messages) error += (error.empty() ? "" : "; ") + m;
  merged["error"] = error.empty() ? json() : json(error);
  merged["seconds"] = seconds;
  MergedReport out;
  out.json = merged.dump(2) + "\n";
  out.markdown = report::render_markdown(from_json(merged, svg_names).run);
  return out;
}

}  // namespace driftflow
