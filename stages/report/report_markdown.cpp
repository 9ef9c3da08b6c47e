// report.md: the paper's table with the AR(1) baseline beside it, the Allan figures, the plots,
// the inputs and their faults, and the warnings.
#include <cstdio>
#include <sstream>

#include "engine/table.hpp"
#include "report/report_model.hpp"

namespace driftflow::report {

namespace {

std::string motion_text(const LaneReport& l) {
  return l.motion_samples ? std::to_string(*l.motion_samples) : "-";
}

void std_table(std::ostringstream& o, const RunReport& r) {
  o << "## Standard deviation after the prior window\n\n"
    << "| lane | samples | raw std | compensated std | ratio | AR(1) KF std | AR(1) ratio | tau "
       "| m | l | motion | what the ratio says |\n"
    << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const LaneReport& l : r.lanes) {
    o << "| " << l.account->info.name << " | " << l.account->evaluated << " | " << fmt(l.raw_std)
      << " | " << fmt(l.comp_std) << " | " << fmt(l.ratio, 3) << " | "
      << (l.has_baseline ? fmt(l.ar1_std) : "-") << " | "
      << (l.has_baseline ? fmt(l.ar1_ratio, 3) : "-") << " | " << int_or_dash(l.tau) << " | "
      << int_or_dash(l.m) << " | " << int_or_dash(l.l) << " | " << motion_text(l) << " | "
      << l.ratio_meaning << " |\n";
  }
  o << "\nThe ratio is the paper's figure: the standard deviation (N-1) of the output over that "
       "of the raw input, on the same samples after the prior window. The AR(1) columns run "
       "the paper's baseline, a Kalman filter on an AR(1) model of the raw prior window, on "
       "the same lane for comparison. On noise that is close to white both filters mostly "
       "pull each sample towards its prediction, so a ratio near 0.5 says little about drift; "
       "the Allan deviation below tells drift from white noise. The last column says so per "
       "lane: "
       "'ratio ~ gain' where the prior's AR(1) coefficient phi is under 0.3 in size, and that "
       "the ratio says nothing under adaptive: rest_level, whose output at rest is the rest "
       "level (docs/MOTION.md). Motion: the samples the filter "
       "judged as motion and let through (adaptive: motion, unchanged; rest_level, with the "
       "tracked drift removed; docs/MOTION.md); they "
       "count in the standard deviations, so on a moving lane the ratio mixes rest and "
       "motion.\n\n";
}

void allan_table(std::ostringstream& o, const RunReport& r) {
  bool any = false;
  for (const LaneReport& l : r.lanes) any = any || l.has_allan;
  if (!any) return;
  o << "## Allan deviation\n\n"
    << "| lane | sample period (s) | N raw | N compensated | B raw | B compensated | K raw | K "
       "compensated | angle raw | angle compensated |\n"
    << "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const LaneReport& l : r.lanes) {
    if (!l.has_allan) continue;
    const LaneAccumulator& a = *l.account;
    const NoiseParameters &raw = l.allan_raw.noise, &comp = l.allan_comp.noise;
    o << "| " << a.info.name << " | " << fmt(a.dt) << " | " << term_text(raw.arw_N) << " | "
      << term_text(comp.arw_N) << " | " << term_text(raw.bias_instability_B) << " | "
      << term_text(comp.bias_instability_B) << " | " << term_text(raw.rrw_K) << " | "
      << term_text(comp.rrw_K) << " | " << fmt(a.angle_raw) << " | " << fmt(a.angle_comp) << " |\n";
  }
  o << "\nThe fully overlapping Allan deviation of the rate after the prior window (IEEE Std "
       "952, exact: docs/ALLAN.md), at octave cluster times with at least 9 clusters, and the "
       "noise terms read where the curve has their slope: angle random walk N (slope -1/2, at "
       "1 s, in the lane's units times s^0.5; for deg/s, times 60 gives deg/sqrt(h)), bias "
       "instability B (the minimum over 0.664, in the lane's units), rate random walk K (slope "
       "+1/2, at 3 s, in the lane's units per s^0.5). '<=': only an upper bound, no part of the "
       "curve has that slope (a short run bounds B and K). On the compensated output the curve "
       "describes the filter's output, not the sensor: the Kalman gain scales it, and a rule that "
       "outputs the rest level flattens it. Angle: the rate integrated over the evaluated "
       "samples with the prior mean as bias, in the lane's units times s; at rest it should stay "
       "near zero.\n\n";
}

void inputs(std::ostringstream& o, const RunReport& r) {
  o << "## Inputs and faults\n\n";
  for (const SourceReport& s : r.sources) {
    const SourceFaults f = s.faults ? *s.faults : SourceFaults{};
    o << "- " << s.device << " (" << s.where << "): " << s.rows_written
      << " rows through the stages";
    if (s.rows_read > s.rows_written) {
      o << " (" << s.rows_read << " read: the run ended before " << s.rows_read - s.rows_written
        << " of them were written)";
    }
    std::uint64_t bad = 0;
    for (const LaneFaults& l : f.lanes) bad += l.bad_rows;
    o << "; " << bad << " bad cells";
    o << "; time stamps: " << f.time_backwards << " not increasing, " << f.time_jumps << " jumps, "
      << f.time_unreadable << " unreadable";
    if (f.blank_lines) o << "; " << f.blank_lines << " blank lines";
    if (f.comment_lines) o << "; " << f.comment_lines << " comment lines";
    if (f.garbage_lines) o << "; " << f.garbage_lines << " lines that did not parse";
    if (f.dropped_lines) {
      o << "; " << f.dropped_lines << " lines dropped whole (cut by opening or losing the device, "
        << "or left unread by a stop)";
    }
    if (f.reopens) {
      char away[32];
      std::snprintf(away, sizeof away, "%.3g", f.away_s);
      o << "; reopened " << f.reopens << " times (away " << away << " s in all)";
    }
    if (f.reconnects) {
      char away[32];
      std::snprintf(away, sizeof away, "%.3g", f.away_s);
      o << "; reconnected to the broker " << f.reconnects << " times (away " << away
        << " s in all)";
    }
    if (f.lost_samples) o << "; " << f.lost_samples << " samples lost (by the time stamps)";
    if (f.overflow) o << "; " << f.overflow << " messages dropped (queue full)";
    if (f.other_topics) o << "; " << f.other_topics << " messages on topics of no device";
    o << "\n";
  }
}

}  // namespace

std::string render_markdown(const RunReport& r) {
  std::ostringstream o;
  o << "# Pipeline " << r.pipeline << "\n\n";
  o << "Run " << r.status << " in " << fmt(r.seconds, 3) << " s";
  if (!r.error.empty()) o << ": " << r.error;
  o << ". Prior window: " << r.n_min << " samples per lane. Stages:";
  if (r.stages.empty()) o << " none (outputs are the raw values)";
  for (std::size_t i = 0; i < r.stages.size(); ++i) o << (i ? " ->" : "") << " " << r.stages[i];
  o << ".";
  for (const std::string& p : r.plugins) o << " Loaded " << p << ".";
  o << "\n\n";
  std_table(o, r);
  allan_table(o, r);
  for (const SourceReport& s : r.sources) {
    if (!s.svg.empty()) o << "![" << s.device << "](" << s.svg << ")\n\n";
  }
  inputs(o, r);
  std::vector<std::string> warnings;
  for (const LaneReport& l : r.lanes) {
    for (const std::string& w : l.warnings) warnings.push_back(l.account->info.name + ": " + w);
  }
  if (!warnings.empty()) {
    o << "\n## Warnings\n\n";
    for (const std::string& w : warnings) o << "- " << w << "\n";
  }
  return o.str();
}

}  // namespace driftflow::report
