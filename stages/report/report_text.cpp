// The report's summary for a terminal: the paper-style table, what the ratio says, and the
// Allan figures, as aligned text.
#include <map>

#include "engine/table.hpp"
#include "report/report_model.hpp"

namespace driftflow::report {

std::string render_text(const RunReport& r) {
  std::vector<std::string> head = {
      r.by_column ? "column" : "lane", "raw std", "comp std", "ratio", "tau", "m", "l", "motion"};
  if (r.baseline) head.insert(head.end(), {"AR(1) std", "AR(1) ratio"});
  Table t(head);
  std::uint64_t missing = 0, held = 0, skipped = 0;
  for (const LaneReport& l : r.lanes) {
    const LaneAccumulator& a = *l.account;
    std::vector<std::string> row = {
        shown_name(r, l),   fmt(l.raw_std),
        fmt(l.comp_std),    fmt(l.ratio, 3),
        int_or_dash(l.tau), int_or_dash(l.m),
        int_or_dash(l.l),   l.motion_samples ? std::to_string(*l.motion_samples) : "-"};
    if (r.baseline) {
      row.push_back(l.has_baseline ? fmt(l.ar1_std) : "-");
      row.push_back(l.has_baseline ? fmt(l.ar1_ratio, 3) : "-");
    }
    t.add(row);
    missing += a.missing;
    held += a.held;
    skipped += a.skipped;
  }
  std::string out = t.str();
  // What the ratio says, once per kind of lane, grouped by the text before its figures, so
  // lanes with different phi share a line.
  std::map<std::string, std::string> meanings;
  for (const LaneReport& l : r.lanes) {
    if (l.ratio_meaning.empty()) continue;
    const std::string kind = l.ratio_meaning.substr(0, l.ratio_meaning.find(" ("));
    std::string& names = meanings[kind];
    names += (names.empty() ? "" : ", ") + shown_name(r, l);
  }
  for (const auto& [kind, names] : meanings) out += "ratio, " + names + ": " + kind + "\n";
  bool any = false;
  Table al({r.by_column ? "column" : "lane", "dt (s)", "N raw", "N comp", "B raw", "B comp",
            "K raw", "K comp", "angle raw", "angle comp"});
  for (const LaneReport& l : r.lanes) {
    if (!l.has_allan) continue;
    any = true;
    const LaneAccumulator& a = *l.account;
    const NoiseParameters &raw = l.allan_raw.noise, &comp = l.allan_comp.noise;
    al.add({shown_name(r, l), fmt(a.dt), term_text(raw.arw_N), term_text(comp.arw_N),
            term_text(raw.bias_instability_B), term_text(comp.bias_instability_B),
            term_text(raw.rrw_K), term_text(comp.rrw_K), fmt(a.angle_raw), fmt(a.angle_comp)});
  }
  if (any) {
    out +=
        "\nNoise terms of the exact Allan deviation (N in units * s^0.5, B in units, K in units "
        "/ s^0.5; '<=' a bound) and the angle integrated after the prior window, bias = prior "
        "mean (units * s)\n" +
        al.str();
  }
  if (missing + held + skipped > 0) {
    out += "\nafter the prior window: " + std::to_string(missing) +
           " samples without a measurement (the filter predicted, the output is nan), " +
           std::to_string(held) + " held at the last good value, " + std::to_string(skipped) +
           " skipped; the figures leave out those without an output\n";
  }
  return out;
}

}  // namespace driftflow::report
