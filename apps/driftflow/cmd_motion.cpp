// driftflow motion: how the compensator handles motion.
//
// On a static recording (the default): known motion is added to its real resting noise
// (analysis/motion_eval.hpp), the truth is known, and each scenario gives the RMSE
// during motion, the integrated-angle error of each turn, the rest std ratio and the recovery
// time, beside the same for the paper's fixed filter (adaptive: none).
//
// On a real moving recording (--moving): there is no truth, so the output is compared with the
// raw rate. Still samples: every sample within 0.25 s of them is within 4 prior sigmas of the
// prior mean. Moving samples: more than 10 prior sigmas from it. Figures: the std ratio on the
// still samples; on the moving ones the peak ratio max|out - b| / max|raw - b|, the RMS of
// out - raw relative to the RMS of raw - b, and the lag (in samples, -20..20) that maximises
// the correlation of out - b with raw - b.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include <driftflow/error.hpp>
#include <driftflow/metrics.hpp>

#include "analysis/motion_eval.hpp"
#include "analysis/svg_plot.hpp"
#include "app_util.hpp"
#include "commands.hpp"
#include "compensator_flags.hpp"
#include "engine/output_file.hpp"
#include "engine/table.hpp"

namespace driftflow::cli {

namespace {

// What the command prints, kept for --markdown as a report: a heading, then per table its title,
// notes, the table and its legend.
struct MarkdownReport {
  std::string text;
  void section(const std::string& title, const std::vector<std::string>& notes, const Table& t,
               const std::string& legend) {
    text += "\n## " + title + "\n\n";
    for (const std::string& n : notes) text += n + "\n\n";
    text += t.markdown() + "\n" + legend + "\n";
  }
};

// The sample rate: given, or from the file's time column.
double rate_of(const ColumnValues& c, double given) {
  if (given > 0) return given;
  if (!(c.period > 0)) throw Error(c.no_period + "; give the sample rate with --rate");
  return 1 / c.period;
}

std::string pct(double v) {
  return fmt(v, 3) + "%";
}

plot::Panel panel(std::string title, std::string x, std::string y) {
  plot::Panel p;
  p.title = std::move(title);
  p.x_label = std::move(x);
  p.y_label = std::move(y);
  return p;
}

plot::Series series(std::string label, std::string color, bool dashed = false) {
  plot::Series s;
  s.label = std::move(label);
  s.color = std::move(color);
  s.dashed = dashed;
  return s;
}

// The constant rates of the retention table by size, the two signs together (the k-th constant
// of motion::retention_scenarios and the (k+5)-th): the mean of what each sign keeps is the
// rule's retention with the resting noise's own wander over the segment cancelled to first
// order; "wander" is that noise's share, kept ideal (+) - 100%, which adds to one sign what it
// takes from the other. `results` per scenario, per setting (chosen, paper, AR(1)).
void print_both_signs(const std::vector<motion::Scenario>& slow,
                      const std::vector<std::vector<motion::Result>>& results, double sigma,
                      nlohmann::json& j, MarkdownReport& md) {
  const auto constant = [&](std::size_t k) {
    return k < slow.size() && slow[k].motions.size() == 1 && slow[k].motions[0].kind == "constant";
  };
  const std::string title =
      "Constant rates, both signs (the mean of + and - is what the rule "
      "keeps, the noise's wander cancelled)";
  Table t({"rate", "kept", "kept +", "kept -", "wander", "kept paper", "kept AR(1)"});
  std::size_t rows = 0;
  for (std::size_t k = 0; k < 5 && constant(k) && constant(k + 5); ++k, ++rows) {
    const std::vector<motion::Result>& plus = results[k];
    const std::vector<motion::Result>& minus = results[k + 5];
    const auto both = [&](std::size_t i) { return (plus[i].retention + minus[i].retention) / 2; };
    // The rate in sigmas (0.5 to 20: rounded off the last bits of the division).
    const double sd = std::round(1e9 * slow[k].truth[slow[k].motions[0].begin] / sigma) / 1e9;
    const double wander = plus[0].retention_ideal - 1;
    t.add({fmt(sd) + " sigma", pct(100 * both(0)), pct(100 * plus[0].retention),
           pct(100 * minus[0].retention), pct(100 * wander), pct(100 * both(1)),
           pct(100 * both(2))});
    j["retention_both_signs"].push_back({{"sigmas", sd},
                                         {"chosen", both(0)},
                                         {"chosen_plus", plus[0].retention},
                                         {"chosen_minus", minus[0].retention},
                                         {"wander", wander},
                                         {"paper", both(1)},
                                         {"ar1_kf", both(2)}});
  }
  if (rows == 0) return;
  const std::string legend =
      "kept: (kept + + kept -) / 2 of a constant rate of 5,000 samples, of the chosen settings; "
      "kept +, kept -: each sign alone, as in the table above; wander: kept ideal (+) - 100%, "
      "the resting noise's own mean over the segment against the prior's, as a share of the "
      "rate: it adds to a rate of one sign what it takes from the other, and no rule can know it "
      "at the onset; kept paper, kept AR(1): the two signs' mean for those filters.";
  std::cout << "\n" << title << "\n" << t.str() << "\n" << legend << "\n";
  md.section(title, {}, t, legend);
}

// Signal retention: slow rates near the noise (motion::retention_scenarios) for the chosen
// settings, the paper's filter and the AR(1) baseline (`settings`, in that order).
void print_retention(const std::vector<motion::Scenario>& slow, std::span<const double> x,
                     double rate, double sigma, const std::vector<CompensatorOptions>& settings,
                     bool after_table, nlohmann::json& j, MarkdownReport& md) {
  const std::size_t n_min = static_cast<std::size_t>(settings.front().n_min);
  const std::string title =
      "Signal retention: slow rates added to the resting noise (sigma = " + fmt(sigma) +
      " deg/s, the prior's std)";
  std::cout << (after_table ? "\n" : "") << title << "\n";
  std::string alarm_note;
  if (slow.empty()) {
    std::cout << "none fits: each needs at least " << std::lround(17 * rate) + 5000
              << " samples after the prior window (a shorter --n-min leaves more)\n";
    return;
  }
  std::vector<std::vector<double>> rest;
  motion::FalseAlarms alarms;  // the chosen settings' (the first)
  for (const CompensatorOptions& o : settings) {
    rest.push_back(
        motion::output_on_rest(x, o, x.size() - n_min, rest.empty() ? &alarms : nullptr));
  }
  const char* keys[] = {"chosen", "paper", "ar1_kf"};
  Table t({"scenario", "kept", "kept ideal", "kept paper", "kept AR(1)", "rmse raw", "rmse",
           "rmse paper", "rmse AR(1)", "rest before", "rest after", "detect s"});
  std::vector<std::vector<motion::Result>> results;  // per scenario, per setting
  for (const motion::Scenario& s : slow) {
    std::vector<motion::Result> r;
    for (std::size_t i = 0; i < settings.size(); ++i) {
      r.push_back(motion::evaluate(s, x, settings[i], rate, nullptr, rest[i]));
    }
    t.add({s.name, pct(100 * r[0].retention), pct(100 * r[0].retention_ideal),
           pct(100 * r[1].retention), pct(100 * r[2].retention), fmt(r[0].rmse_raw),
           fmt(r[0].rmse_comp), fmt(r[1].rmse_comp), fmt(r[2].rmse_comp),
           fmt(r[0].rest_ratio_before, 3), fmt(r[0].rest_ratio_after, 3),
           std::isnan(r[0].detect_s) ? "-" : fmt(r[0].detect_s, 3)});
    nlohmann::json o;
    o["scenario"] = s.name;
    o["retention_ideal"] = r[0].retention_ideal;
    for (std::size_t i = 0; i < settings.size(); ++i) {
      const motion::Result& x_i = r[i];
      o[keys[i]] = {{"retention", x_i.retention},
                    {"rmse_raw", x_i.rmse_raw},
                    {"rmse", x_i.rmse_comp},
                    {"rest_ratio_before", x_i.rest_ratio_before},
                    {"rest_ratio_after", x_i.rest_ratio_after},
                    {"detect_s", std::isnan(x_i.detect_s) ? nlohmann::json(nullptr)
                                                          : nlohmann::json(x_i.detect_s)},
                    {"motion_samples", x_i.motion_samples}};
    }
    j["retention"].push_back(o);
    results.push_back(std::move(r));
  }
  j["retention_sigma"] = sigma;
  // False alarms: the chosen settings on the recording's rest alone.
  if (settings.front().lets_motion_through() && settings.front().method == Method::akf_psr) {
    const double rest_s = static_cast<double>(x.size() - n_min) / rate;
    j["false_alarms"] = {
        {"episodes", alarms.episodes}, {"samples", alarms.samples}, {"rest_s", rest_s}};
    alarm_note = "false alarms at rest (the chosen settings on the recording alone): " +
                 std::to_string(alarms.episodes) + " episodes, " + std::to_string(alarms.samples) +
                 " samples judged moving, in " + fmt(rest_s, 4) + " s after the prior";
    std::cout << alarm_note << "\n";
  }
  const std::string legend =
      "kept: the share of the added angle in the output, sum(out - out on rest alone) / "
      "sum(added) over the segment and 2 s after (for a sine, the share of its amplitude); kept "
      "ideal: sum(raw - prior mean) / sum(added), a reference: its distance from 100% is how "
      "far the resting noise's mean over the segment is from the prior's; rmse: against the true "
      "rate during the segment (deg/s); "
      "rest before/after: output/raw std at rest before the segment and from 2 s after it; "
      "detect: until the first sample judged as motion.";
  std::cout << t.str() << "\n" << legend << "\n";
  md.section(title,
             alarm_note.empty() ? std::vector<std::string>{} : std::vector<std::string>{alarm_note},
             t, legend);
  print_both_signs(slow, results, sigma, j, md);
}

// The angle a user integrates, against truth (motion::mixed_scenario): for the chosen
// settings, the paper's filter and the AR(1) baseline (`settings`, in that order) beside the
// raw rate minus the prior's mean. With `panels`, adds the angle error over time.
void print_mixed(std::span<const double> x, double rate, double sigma,
                 const std::vector<CompensatorOptions>& settings, const std::string& chosen_label,
                 bool after_table, nlohmann::json& j, std::vector<plot::Panel>* panels,
                 MarkdownReport& md) {
  const std::size_t n_min = static_cast<std::size_t>(settings.front().n_min);
  const motion::Scenario s = motion::mixed_scenario(rate, sigma);
  const std::vector<double> noise = motion::extend_by_mirroring(x, n_min + s.truth.size());
  const bool mirrored = x.size() < noise.size();
  const double bias = mean(x.subspan(0, n_min));
  std::size_t turns = 0, slow = 0, sines = 0;
  for (const motion::Motion& m : s.motions) {
    (m.kind == "turn" ? turns : m.kind == "constant" ? slow : sines) += 1;
  }
  const std::string title =
      "The integrated angle against truth: " +
      fmt(static_cast<double>(s.truth.size()) / rate / 60, 3) + " min of rest with " +
      std::to_string(turns) + " turns, " + std::to_string(slow) + " slow rates and " +
      std::to_string(sines) + " sinusoids added (motion::mixed_scenario)" +
      (mirrored ? "; the recording is shorter, so its noise is reused, mirrored" : "");
  std::cout << (after_table ? "\n" : "") << title << "\n";
  std::vector<double> raw(s.truth.size());
  for (std::size_t k = 0; k < raw.size(); ++k) raw[k] = noise[n_min + k] + s.truth[k];
  std::vector<double> raw_running, running;
  const motion::AngleError a_raw = motion::angle_error(raw, s, bias, rate, &raw_running);
  const char* keys[] = {"chosen", "paper", "ar1_kf"};
  const char* labels[] = {"", "paper (none)", "AR(1) KF"};
  const char* colors[] = {"#1f77b4", "#d62728", "#2ca02c"};
  Table t({"output", "angle error at end (deg)", "rms angle error (deg)", "max (deg)",
           "rms / raw's", "rest ratio"});
  t.add({"raw - prior mean", fmt(a_raw.final_deg, 4), fmt(a_raw.rms_deg, 4), fmt(a_raw.max_deg, 4),
         "1", "1"});
  nlohmann::json o;
  o["scenario"] = s.name;
  o["seconds"] = static_cast<double>(s.truth.size()) / rate;
  o["noise_mirrored"] = mirrored;
  o["raw"] = {
      {"final_deg", a_raw.final_deg}, {"rms_deg", a_raw.rms_deg}, {"max_deg", a_raw.max_deg}};
  plot::Panel p = panel("integrated angle error against truth, mixed scenario", "time (s)", "deg");
  const std::size_t step = std::max<std::size_t>(1, s.truth.size() / 2000);
  const auto add_series = [&](const std::string& label, const std::string& color,
                              const std::vector<double>& running) {
    plot::Series sr = series(label, color);
    for (std::size_t k = 0; k < running.size(); k += step) {
      sr.x.push_back(static_cast<double>(k) / rate);
      sr.y.push_back(running[k]);
    }
    p.series.push_back(std::move(sr));
  };
  add_series("raw - prior mean", "#999999", raw_running);
  for (std::size_t i = 0; i < settings.size(); ++i) {
    std::vector<double> out;
    const motion::Result r = motion::evaluate(s, noise, settings[i], rate, &out);
    const std::span<const double> after(out.data() + n_min, s.truth.size());
    const motion::AngleError a = motion::angle_error(after, s, bias, rate, &running);
    const double rel = a_raw.rms_deg > 0 ? a.rms_deg / a_raw.rms_deg : NAN;
    const std::string label = i == 0 ? chosen_label : labels[i];
    t.add({label, fmt(a.final_deg, 4), fmt(a.rms_deg, 4), fmt(a.max_deg, 4), fmt(rel, 3),
           fmt(r.rest_ratio, 3)});
    o[keys[i]] = {{"final_deg", a.final_deg},   {"rms_deg", a.rms_deg},
                  {"max_deg", a.max_deg},       {"rms_over_raw", rel},
                  {"rest_ratio", r.rest_ratio}, {"motion_samples", r.motion_samples}};
    add_series(label, colors[i], running);
  }
  j["mixed"] = o;
  if (panels) panels->push_back(std::move(p));
  const std::string legend =
      "angle error: the sum of (output - prior mean - true rate) dt from the end of the prior "
      "window; rms over the whole scenario; rms / raw's: against the raw rate minus the prior "
      "mean, which keeps every rotation and all of the drift; rest ratio: output/raw std at "
      "rest, which a rule that outputs the rest level drives to 0 and which then says nothing "
      "of drift.";
  std::cout << t.str() << "\n" << legend << "\n";
  md.section(title, {}, t, legend);
}

// The trade-off of min_rate (rest_level): for each factor f, min_rate = f sigma, the share kept
// of constant rates of 0.5, 1 and 2 sigma (the mean of the two signs), the rest std ratio before
// them, the false alarms on the recording alone and the mixed scenario's angle error against raw's.
// With `panels`, adds the two plots of it.
void print_sweep(std::span<const double> x, double rate, double sigma, CompensatorOptions o,
                 const std::vector<double>& factors, nlohmann::json& j,
                 std::vector<plot::Panel>* panels, MarkdownReport& md) {
  const std::size_t n_min = static_cast<std::size_t>(o.n_min);
  if (!o.outputs_rest_level()) {
    throw Error(
        "--sweep-min-rate sweeps min_rate, a parameter of adaptive rest_level (the "
        "default); these settings choose adaptive " +
        o.rule());
  }
  const std::size_t after = x.size() - n_min;
  std::vector<motion::Scenario> slow;
  // +0.5, +1, +2, then -0.5, -1, -2 sigma: each figure kept is the mean of the two signs (see
  // print_both_signs).
  for (motion::Scenario& s : motion::retention_scenarios(rate, sigma, after)) {
    for (const char* c : {"0.5 ", "1 ", "2 ", "-0.5 ", "-1 ", "-2 "}) {
      if (s.name.rfind("constant " + std::string(c), 0) == 0) slow.push_back(std::move(s));
    }
  }
  if (slow.size() != 6) {
    throw Error("the min_rate sweep needs " + std::to_string(std::lround(17 * rate) + 5000) +
                " samples after the prior window; there are " + std::to_string(after));
  }
  const motion::Scenario mixed = motion::mixed_scenario(rate, sigma);
  const std::vector<double> noise = motion::extend_by_mirroring(x, n_min + mixed.truth.size());
  const double bias = mean(x.subspan(0, n_min));
  std::vector<double> raw(mixed.truth.size());
  for (std::size_t k = 0; k < raw.size(); ++k) raw[k] = noise[n_min + k] + mixed.truth[k];
  const double raw_rms = motion::angle_error(raw, mixed, bias, rate).rms_deg;
  const double rest_s = static_cast<double>(after) / rate;
  const std::string title = "min_rate trade-off (adaptive rest_level; sigma = " + fmt(sigma) +
                            ", the prior's std, in the lane's units)";
  std::cout << title << "\n";
  Table t({"min_rate / sigma", "min_rate", "kept 0.5 sd", "kept 1 sd", "kept 2 sd", "rest ratio",
           "alarms/h", "angle rms / raw's"});
  plot::Panel kept =
      panel("share kept of a constant rate of 5,000 samples", "min_rate / sigma", "kept (%)");
  plot::Panel cost = panel("what it costs and gains at rest", "min_rate / sigma", "ratio");
  plot::Series k05 = series("0.5 sigma", "#9467bd"), k1 = series("1 sigma", "#1f77b4"),
               k2 = series("2 sigma", "#2ca02c");
  plot::Series rr = series("rest std ratio", "#ff7f0e"),
               ar = series("angle rms / raw's (mixed)", "#d62728");
  for (const double f : factors) {
    const double threshold = f * sigma;
    set_option(o, "min_rate", threshold);
    motion::FalseAlarms alarms;
    const std::vector<double> rest = motion::output_on_rest(x, o, after, &alarms);
    std::vector<double> share;
    double rest_ratio = 0;
    for (const motion::Scenario& s : slow) {
      const motion::Result r = motion::evaluate(s, x, o, rate, nullptr, rest);
      share.push_back(r.retention);
      rest_ratio = std::max(rest_ratio, r.rest_ratio_before);
    }
    for (std::size_t i = 0; i < 3; ++i) share[i] = (share[i] + share[i + 3]) / 2;
    share.resize(3);
    std::vector<double> out;
    motion::evaluate(mixed, noise, o, rate, &out);
    const double angle =
        motion::angle_error(std::span<const double>(out).subspan(n_min), mixed, bias, rate)
            .rms_deg /
        raw_rms;
    const double per_hour = 3600 * static_cast<double>(alarms.episodes) / rest_s;
    t.add({fmt(f, 3), fmt(threshold), pct(100 * share[0]), pct(100 * share[1]), pct(100 * share[2]),
           fmt(rest_ratio, 3), fmt(per_hour, 3), fmt(angle, 3)});
    j["min_rate_sweep"].push_back({{"factor", f},
                                   {"min_rate", threshold},
                                   {"kept", share},
                                   {"rest_ratio", rest_ratio},
                                   {"false_alarms_per_hour", per_hour},
                                   {"angle_rms_over_raw", angle}});
    for (plot::Series* s : {&k05, &k1, &k2, &rr, &ar}) s->x.push_back(f);
    k05.y.push_back(100 * share[0]);
    k1.y.push_back(100 * share[1]);
    k2.y.push_back(100 * share[2]);
    rr.y.push_back(rest_ratio);
    ar.y.push_back(angle);
  }
  const std::string legend =
      "kept: of constant rates of 0.5, 1 and 2 sigma for 5,000 samples, the mean of the two "
      "signs (as in the table of both signs); rest ratio: output/raw std at rest before them, the "
      "largest; alarms/h: episodes "
      "judged moving on the recording alone; angle: the mixed scenario's RMS angle error over "
      "raw's. A larger min_rate takes more slow change for bias: fewer false alarms, less of a "
      "slow rotation kept.";
  std::cout << t.str() << "\n" << legend << "\n";
  md.section(title, {}, t, legend);
  if (panels) {
    kept.series = {k05, k1, k2};
    cost.series = {rr, ar};
    panels->push_back(std::move(kept));
    panels->push_back(std::move(cost));
  }
}

// What every part of one `driftflow motion` run reads: the recording, the settings beside each
// other, and what the run writes (JSON, Markdown, plot panels).
struct MotionRun {
  std::span<const double> x;  // deg/s, from --start on
  double rate = 0;
  std::size_t n_min = 0;
  CompensatorOptions chosen, paper, paper_clip, ar1;
  std::string chosen_label, column;
  bool plot = false;  // --plot given
  nlohmann::json& j;
  MarkdownReport& md;
  std::vector<plot::Panel>& panels;
};

// The panels of the 100 deg/s turn: 1 s before to 3 s after it, the rate, the error against
// the truth and the angle from the turn's start, for raw, truth, the chosen settings and the
// paper's filter (`out_c`, `out_p`: their whole outputs).
std::vector<plot::Panel> turn_panels(const MotionRun& r, const motion::Scenario& s,
                                     const std::vector<double>& out_c,
                                     const std::vector<double>& out_p) {
  // Around the turn: 1 s before to 3 s after, and the angle from the turn's start.
  const motion::Motion& m = s.motions.front();
  const std::size_t a =
      m.begin > static_cast<std::size_t>(r.rate) ? m.begin - static_cast<std::size_t>(r.rate) : 0;
  const std::size_t b = std::min(s.truth.size(), m.end + static_cast<std::size_t>(3 * r.rate));
  const double bias = mean(std::span<const double>(r.x).subspan(0, r.n_min));
  plot::Panel rp = panel("rate around a 90-degree turn at 100 deg/s peak", "time (s)", "deg/s");
  plot::Panel ap = panel("integrated angle (prior mean removed)", "time (s)", "deg");
  plot::Series raw = series("raw", "#999999");
  plot::Series tru = series("truth", "#000000", true);
  plot::Series oc = series(r.chosen_label, "#1f77b4");
  plot::Series op = series("paper (none)", "#d62728");
  plot::Series ar = series("raw", "#999999");
  plot::Series at = series("truth", "#000000", true);
  plot::Series ac = series(r.chosen_label, "#1f77b4");
  plot::Series apa = series("paper (none)", "#d62728");
  plot::Panel ep =
      panel("error against the truth (output - prior mean - true rate)", "time (s)", "deg/s");
  plot::Series er = series("raw", "#999999");
  plot::Series epp = series("paper (none)", "#d62728");
  plot::Series ec = series(r.chosen_label, "#1f77b4");
  double th_r = 0, th_t = 0, th_c = 0, th_p = 0;
  for (std::size_t k = a; k < b; ++k) {
    const double tk = static_cast<double>(k) / r.rate;
    const double rw = r.x[r.n_min + k] + s.truth[k];
    for (plot::Series* sr : {&raw, &tru, &oc, &op}) sr->x.push_back(tk);
    raw.y.push_back(rw - bias);
    tru.y.push_back(s.truth[k]);
    oc.y.push_back(out_c[r.n_min + k] - bias);
    op.y.push_back(out_p[r.n_min + k] - bias);
    for (plot::Series* sr : {&er, &epp, &ec}) sr->x.push_back(tk);
    er.y.push_back(rw - bias - s.truth[k]);
    epp.y.push_back(out_p[r.n_min + k] - bias - s.truth[k]);
    ec.y.push_back(out_c[r.n_min + k] - bias - s.truth[k]);
    if (k >= m.begin) {
      th_r += (rw - bias) / r.rate;
      th_t += s.truth[k] / r.rate;
      th_c += (out_c[r.n_min + k] - bias) / r.rate;
      th_p += (out_p[r.n_min + k] - bias) / r.rate;
    }
    for (plot::Series* sr : {&ar, &at, &ac, &apa}) sr->x.push_back(tk);
    ar.y.push_back(th_r);
    at.y.push_back(th_t);
    ac.y.push_back(th_c);
    apa.y.push_back(th_p);
  }
  rp.series = {raw, tru, op, oc};
  ap.series = {ar, at, apa, ac};
  ep.series = {er, epp, ec};
  return {rp, ep, ap};
}

// A static recording: the known-motion scenarios, then retention and the mixed scenario, as
// `scenarios` (--scenarios) asks.
void run_static(const MotionRun& r, const std::string& scenarios_, const std::string& file_) {
  const std::size_t after_prior = r.x.size() - r.n_min;
  const double sigma = sample_std(std::span<const double>(r.x).subspan(0, r.n_min));
  const bool all = scenarios_ == "all";
  const auto scenarios = all || scenarios_ == "motion"
                             ? motion::standard_scenarios(r.rate, after_prior)
                             : std::vector<motion::Scenario>{};
  const auto slow = all || scenarios_ == "retention"
                        ? motion::retention_scenarios(r.rate, sigma, after_prior)
                        : std::vector<motion::Scenario>{};
  if (scenarios.empty() && slow.empty() && scenarios_ != "mixed") {
    throw Error(file_ + ": " + std::to_string(after_prior) +
                " samples after the prior window are too few for any scenario (each needs "
                "about 30 s)");
  }
  Table t({"scenario", "rmse raw", "rmse", "rmse paper", "angle err", "angle paper", "angle clip",
           "angle AR(1)", "rest ratio", "rest paper", "resume s", "recovery s", "motion"});
  for (const motion::Scenario& s : scenarios) {
    std::vector<double> out_c, out_p;
    const motion::Result c = motion::evaluate(s, r.x, r.chosen, r.rate, &out_c);
    const motion::Result p = motion::evaluate(s, r.x, r.paper, r.rate, &out_p);
    const motion::Result pc = motion::evaluate(s, r.x, r.paper_clip, r.rate);
    const motion::Result a1 = motion::evaluate(s, r.x, r.ar1, r.rate);
    const bool turn = std::any_of(s.motions.begin(), s.motions.end(),
                                  [](const motion::Motion& m) { return m.angle != 0; });
    t.add({s.name, fmt(c.rmse_raw), fmt(c.rmse_comp), fmt(p.rmse_comp),
           turn ? pct(c.angle_error_pct) : "-", turn ? pct(p.angle_error_pct) : "-",
           turn ? pct(pc.angle_error_pct) : "-", turn ? pct(a1.angle_error_pct) : "-",
           fmt(c.rest_ratio, 3), fmt(p.rest_ratio, 3), fmt(c.resume_s, 2), fmt(c.recovery_s, 2),
           std::to_string(c.motion_samples)});
    nlohmann::json o;
    o["scenario"] = s.name;
    for (const auto& [key, res] : {std::pair{"chosen", &c}, std::pair{"paper", &p},
                                   std::pair{"paper_stream_clip", &pc}, std::pair{"ar1_kf", &a1}}) {
      o[key] = {{"rmse_raw", res->rmse_raw},
                {"rmse", res->rmse_comp},
                {"angle_error_pct", res->angle_error_pct},
                {"rest_ratio", res->rest_ratio},
                {"recovery_s", res->recovery_s},
                {"resume_s", res->resume_s},
                {"peak_ratio", res->peak_ratio},
                {"motion_samples", res->motion_samples}};
    }
    r.j["scenarios"].push_back(o);
    if (s.name.find("peak 100") != std::string::npos && r.plot)
      r.panels = turn_panels(r, s, out_c, out_p);
  }
  if (scenarios.empty()) {
    if (all || scenarios_ == "motion") {
      std::cout << "No motion scenario fits: each needs about 30 s after the prior window.\n";
    }
  } else {
    const std::string legend =
        "rmse: against the true rate during motion (deg/s); angle err: |integrated - true| / "
        "true, per turn, the worst; rest ratio: output/raw std at rest before and 2 s after "
        "motion; resume: until the first output that is not the input; recovery: until the "
        "1 s std is at most 10% above rest; motion: samples judged as motion. 'paper': the "
        "same filter with adaptive none; 'clip': that with the stream clip too (the paper's "
        "experiment); 'AR(1)': the paper's baseline.";
    std::cout << t.str() << "\n" << legend << "\n";
    r.md.section("Known motion on the resting noise", {}, t, legend);
  }
  if (all || scenarios_ == "retention")
    print_retention(slow, r.x, r.rate, sigma, {r.chosen, r.paper, r.ar1}, !scenarios.empty(), r.j,
                    r.md);
  if (all || scenarios_ == "mixed") {
    print_mixed(r.x, r.rate, sigma, {r.chosen, r.paper, r.ar1}, "chosen (" + r.chosen_label + ")",
                !scenarios.empty() || !slow.empty(), r.j, r.plot ? &r.panels : nullptr, r.md);
  }
}

// A real moving recording, without truth: the output against the raw rate on its still and
// moving parts, for the chosen settings and the paper's filter.
void run_moving(const MotionRun& r) {
  const double bias = mean(std::span<const double>(r.x).subspan(0, r.n_min));
  const double sigma = sample_std(std::span<const double>(r.x).subspan(0, r.n_min));
  Table t({"settings", "still samples", "still ratio", "moving samples", "peak ratio",
           "rms(out - raw) / rms(raw)", "lag", "judged motion"});
  for (const auto& [name, o] : {std::pair<std::string, CompensatorOptions>{"chosen", r.chosen},
                                std::pair<std::string, CompensatorOptions>{"paper", r.paper}}) {
    Compensator c(o);
    std::vector<double> out(r.x.size());
    for (std::size_t k = 0; k < r.x.size(); ++k) out[k] = c.push(r.x[k]);
    const std::size_t half = static_cast<std::size_t>(std::max(1.0, 0.25 * r.rate));
    std::vector<double> still_raw, still_out;
    double peak_r = 0, peak_o = 0, se = 0, sr = 0;
    std::size_t moving = 0;
    for (std::size_t k = r.n_min; k < r.x.size(); ++k) {
      const double e = r.x[k] - bias;
      if (std::abs(e) > 10 * sigma) {
        ++moving;
        peak_r = std::max(peak_r, std::abs(e));
        peak_o = std::max(peak_o, std::abs(out[k] - bias));
        se += (out[k] - r.x[k]) * (out[k] - r.x[k]);
        sr += e * e;
        continue;
      }
      const std::size_t lo = k >= r.n_min + half ? k - half : r.n_min;
      const std::size_t hi = std::min(r.x.size(), k + half + 1);
      bool still = true;
      for (std::size_t i = lo; i < hi && still; ++i) still = std::abs(r.x[i] - bias) <= 4 * sigma;
      if (still) {
        still_raw.push_back(r.x[k]);
        still_out.push_back(out[k]);
      }
    }
    // The lag that best lines the output up with the raw rate.
    int best_lag = 0;
    double best = -1e300;
    for (int lag = -20; lag <= 20; ++lag) {
      double sum = 0;
      for (std::size_t k = r.n_min + 20; k + 20 < r.x.size(); ++k) {
        sum += (out[static_cast<std::size_t>(static_cast<long>(k) + lag)] - bias) * (r.x[k] - bias);
      }
      if (sum > best) {
        best = sum;
        best_lag = lag;
      }
    }
    const double still_ratio =
        still_raw.size() > 1 ? sample_std(still_out) / sample_std(still_raw) : NAN;
    const double peak_ratio = peak_r > 0 ? peak_o / peak_r : NAN;
    const double rel = sr > 0 ? std::sqrt(se / sr) : NAN;
    const std::uint64_t judged = c.akf() ? c.akf()->motion_samples() : 0;
    t.add({name == "chosen" ? "chosen" : "paper (none)", std::to_string(still_raw.size()),
           fmt(still_ratio, 3), std::to_string(moving), fmt(peak_ratio, 4), fmt(rel, 3),
           std::to_string(best_lag), std::to_string(judged)});
    r.j[name] = {{"still_samples", still_raw.size()}, {"still_ratio", still_ratio},
                 {"moving_samples", moving},          {"peak_ratio", peak_ratio},
                 {"rms_out_minus_raw_rel", rel},      {"lag", best_lag},
                 {"motion_samples", judged}};
    if (r.plot) {
      // The whole recording, a close-up of 1.5 s around its largest rate, and the output's
      // difference from the raw rate there.
      std::size_t top = r.n_min;
      for (std::size_t k = r.n_min; k < r.x.size(); ++k)
        if (std::abs(r.x[k] - bias) > std::abs(r.x[top] - bias)) top = k;
      const std::size_t w = static_cast<std::size_t>(0.75 * r.rate);
      const std::size_t a = top > r.n_min + w ? top - w : r.n_min;
      const std::size_t b = std::min(r.x.size(), top + w);
      if (r.panels.empty()) {
        r.panels = {panel(r.column + ": raw and output over the recording", "time (s)", "deg/s"),
                    panel("close-up around the largest rate", "time (s)", "deg/s"),
                    panel("output - raw in the close-up", "time (s)", "deg/s")};
        plot::Series raw = series("raw", "#999999"), near = series("raw", "#999999");
        for (std::size_t k = 0; k < r.x.size(); ++k) {
          raw.x.push_back(static_cast<double>(k) / r.rate);
          raw.y.push_back(r.x[k]);
          if (k < a || k >= b) continue;
          near.x.push_back(static_cast<double>(k) / r.rate);
          near.y.push_back(r.x[k]);
        }
        r.panels[0].series.push_back(raw);
        r.panels[1].series.push_back(near);
      }
      const std::string label = name == "chosen" ? r.chosen_label : "paper (none)";
      const std::string color = name == "chosen" ? "#1f77b4" : "#d62728";
      plot::Series so = series(label, color), sn = series(label, color), sd = series(label, color);
      for (std::size_t k = 0; k < r.x.size(); ++k) {
        so.x.push_back(static_cast<double>(k) / r.rate);
        so.y.push_back(out[k]);
        if (k < a || k >= b) continue;
        sn.x.push_back(static_cast<double>(k) / r.rate);
        sn.y.push_back(out[k]);
        sd.x.push_back(static_cast<double>(k) / r.rate);
        sd.y.push_back(out[k] - r.x[k]);
      }
      r.panels[0].series.push_back(so);
      r.panels[1].series.push_back(sn);
      r.panels[2].series.push_back(sd);
    }
  }
  const std::string legend =
      "still: the raw rate stays within 4 prior sigmas for 0.25 s either side; moving: more "
      "than 10 sigmas from the prior mean. peak ratio and rms: output against raw on the "
      "moving samples; lag: samples by which the output trails (correlation peak).";
  std::cout << t.str() << "\n" << legend << "\n";
  r.md.section("A real moving recording: the output against the raw rate", {}, t, legend);
}

}  // namespace

void MotionCommand::setup(CLI::App& app) {
  app.description(
      "How the compensator handles motion. On a static recording, known motion (90-degree "
      "turns at 10 to 200 deg/s, back-and-forth turns, a step, sinusoids from 0.2 to 5 Hz) is "
      "added to the recording's real resting noise after the prior window, so the truth is "
      "known; each scenario prints the RMSE against the true rate during motion, the error of "
      "each turn's integrated angle, the rest std ratio and the recovery time, for the given "
      "settings (default: adaptive rest_level) and for the paper's fixed filter. Slow rates "
      "near the noise (0.5 to 20 sigma, a ramp, slow sinusoids) then show how much of a real "
      "rotation "
      "each filter keeps (retention), beside the AR(1) baseline. With --moving "
      "the file is a real moving recording: the output is compared with the raw rate on its "
      "still and moving parts. Rates in deg/s after dividing by --scale.\n\nExamples:\n"
      "  driftflow motion pipelines/data/mpu6050_static_test.csv --column gx_lsb --scale 131\n"
      "  driftflow motion pipelines/data/mpu6050_static_test.csv --column gx_lsb --scale 131 "
      "--n-min 2000 --sweep-min-rate 0.25,0.5,1,2\n"
      "  driftflow motion pipelines/data/ngimu_short_walk_gyro.csv --column gx_dps --moving "
      "--n-min 1000");
  app.add_option("file", file_, "CSV file with a header line")->required()->type_name("FILE.csv");
  app.add_option("--column", column_, "the gyro column, by header name")
      ->required()
      ->type_name("NAME");
  app.add_option("--scale", scale_, "input units per deg/s (131 for MPU-6050 counts); default 1")
      ->type_name("X");
  app.add_option("--json", json_, "write every figure as JSON")->type_name("OUT.json");
  app.add_option("--markdown", markdown_,
                 "write the tables as a Markdown report (report.md), with their legends")
      ->type_name("OUT.md");
  app.add_option("--plot", plot_,
                 "SVG: raw, truth and output around a 100 deg/s turn and their integrated angle "
                 "(static), or raw and output over the recording (--moving)")
      ->type_name("OUT.svg");
  app.add_flag("--moving", moving_, "the file is a real moving recording, without truth");
  app.add_option("--scenarios", scenarios_,
                 "static recordings: motion (turns, steps, sinusoids), retention (slow rates "
                 "near the noise), mixed (10 minutes of rest and motion, the integrated angle "
                 "against truth) or all; default all")
      ->check(CLI::IsMember({"motion", "retention", "mixed", "all"}))
      ->type_name("CHOICE");
  app.add_option("--sweep-min-rate", sweep_,
                 "static recordings: instead of the scenarios, the trade-off of rest_level's "
                 "min_rate, set to each of these multiples of the prior's std in turn "
                 "(e.g. 0.25,0.5,1,2): slow rates kept, rest ratio, false alarms, angle error")
      ->delimiter(',')
      ->type_name("F,F,...");
  app.add_option("--start", start_,
                 "leave out the rows before this time (s), so the prior window is a still part")
      ->type_name("SECONDS");
  flags_.add(app, tool_params::rate);
  add_compensator_flags(flags_, app);
}

int MotionCommand::run() {
  const CompensatorOptions given = compensator_options(flags_);
  if (!(scale_ > 0)) throw Error("--scale must be positive");
  const std::pair<const std::string*, const char*> outputs[] = {
      {&json_, "--json"}, {&plot_, "--plot"}, {&markdown_, "--markdown"}};
  check_output_paths(outputs, file_);
  // A garbled cell after the prior window (a 1e10) is named with its line, as in `filter`: run
  // through the filter, it made it diverge, and the error blamed the filter.
  ColumnValues read =
      read_column(file_, column_, scale_, 0, "", static_cast<std::uint64_t>(given.n_min));
  const double rate = rate_of(read, flags_.number(tool_params::rate));
  std::vector<double>& x = read.values;  // deg/s
  if (start_ > 0) {
    const std::size_t drop = static_cast<std::size_t>(std::lround(start_ * rate));
    if (drop >= x.size()) throw Error("--start " + fmt(start_) + " s is past the end");
    x.erase(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(drop));
  }
  const std::size_t n_min = static_cast<std::size_t>(given.n_min);
  if (x.size() <= n_min) {
    throw Error(file_ + " has " + std::to_string(x.size()) +
                " rows, not more than the prior window (--n-min " + std::to_string(n_min) + ")");
  }
  // Every run below fits on the same prior window, clipped and normalised alike (the settings
  // differ in their rule and the stream clip only): the C-C method runs once, for all of them.
  const CompensatorOptions chosen = motion::with_phase_space(x, given);
  // The paper's fixed filter beside the chosen settings: the same options, adaptive none.
  CompensatorOptions paper = chosen;
  paper.use_fixed_filter();
  // The paper's whole experiment (stream clip too), and its AR(1) baseline: what motion meets
  // without a motion rule.
  CompensatorOptions paper_clip = paper;
  paper_clip.clip_apply = ClipApply::stream;
  CompensatorOptions ar1 = chosen;
  ar1.method = Method::ar1_kf;
  // The chosen settings in tables and plots: their rule's name.
  const std::string chosen_label =
      chosen.method == Method::ar1_kf ? std::string("ar1_kf") : "adaptive " + chosen.rule();
  nlohmann::json j;
  j["file"] = file_;
  j["column"] = column_;
  j["rate_hz"] = rate;
  j["n_min"] = n_min;
  j["start_s"] = start_;
  std::vector<plot::Panel> panels;
  MarkdownReport md;

  if (moving_ && !sweep_.empty())
    throw Error(
        "--sweep-min-rate needs a static recording, with known slow rates added; it "
        "cannot go with --moving");
  if (!moving_ && !sweep_.empty()) {
    // (Checked here, not by CLI11's PositiveNumber, whose message printed DBL_MAX in full.)
    for (const double f : sweep_) {
      if (!(f > 0 && std::isfinite(f)))
        throw Error("--sweep-min-rate: " + fmt(f) + " is not a positive multiple of the std");
    }
    const double sigma = sample_std(std::span<const double>(x).subspan(0, n_min));
    print_sweep(x, rate, sigma, chosen, sweep_, j, plot_.empty() ? nullptr : &panels, md);
  } else if (!moving_) {
    run_static({x, rate, n_min, chosen, paper, paper_clip, ar1, chosen_label, column_,
                !plot_.empty(), j, md, panels},
               scenarios_, file_);
  } else {
    run_moving({x, rate, n_min, chosen, paper, paper_clip, ar1, chosen_label, column_,
                !plot_.empty(), j, md, panels});
  }
  if (!json_.empty()) {
    make_parent_dirs(json_);
    AtomicFile f(json_);
    f.write(j.dump(1) + "\n");
    f.commit();
  }
  if (!markdown_.empty()) {
    make_parent_dirs(markdown_);
    AtomicFile f(markdown_);
    // What the tables can show: the ratio beside what is kept of known motion (static), or
    // beside the raw rate on the moving samples (a real moving recording, no truth).
    const std::string settings =
        !sweep_.empty() ? "adaptive rest_level, min_rate swept" : chosen_label;
    const std::string reading =
        moving_ ? " A real moving recording has no truth: the output is compared with the raw "
                  "rate, and the std ratio on its still parts says nothing of drift under "
                  "adaptive rest_level."
                : " The std ratio at rest is beside what the output keeps of known motion and "
                  "slow rates: on near-white noise a ratio below 1 can be the gain of the "
                  "filter, not drift removed, and under adaptive rest_level it says nothing of "
                  "drift.";
    f.write("# driftflow motion: " + file_ + ", " + column_ + "\n\nSettings: " + settings +
            ", n_min " + std::to_string(n_min) + ", " + fmt(rate) + " Hz." + reading + "\n" +
            (md.text.empty() ? "\nNo scenario fits this recording.\n" : md.text));
    f.commit();
  }
  if (!plot_.empty() && !panels.empty()) {
    make_parent_dirs(plot_);
    AtomicFile f(plot_);
    f.write(plot::render_svg(file_ + ": " + column_, panels));
    f.commit();
  }
  return 0;
}

}  // namespace driftflow::cli
