// The report sink: per lane the paper's figure (standard deviation before and after), the AR(1)
// baseline beside it, the Allan deviation with angle random walk and bias instability, the
// angle drift, the faults, and plots; written as report.json, report.md and one SVG per source.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include <driftflow/akf_psr.hpp>
#include <driftflow/ar1_kalman.hpp>
#include <driftflow/error.hpp>
#include <driftflow/metrics.hpp>
#include <driftflow/pipeline.hpp>

#include "core/builtin.hpp"
#include "core/output_file.hpp"
#include "core/text.hpp"
#include "report/streaming.hpp"
#include "report/svg_plot.hpp"

namespace driftflow {

namespace {

namespace report_params {
inline constexpr std::string_view layout_choices[] = {"lanes", "columns"};
inline constexpr std::string_view baseline_choices[] = {"ar1", "none"};
inline constexpr ParamSpec path{.name = "path",
                                .type = ParamType::text,
                                .doc = "the report's folder; {pipeline} is replaced",
                                .default_string = "out/{pipeline}"};
inline constexpr ParamSpec json{
    .name = "json",
    .type = ParamType::text,
    .doc = "the JSON report, in the folder unless absolute; \"\" for none",
    .default_string = "report.json"};
inline constexpr ParamSpec markdown{
    .name = "markdown",
    .type = ParamType::text,
    .doc = "the report for reading: tables and what they mean; \"\" for none",
    .default_string = "report.md"};
inline constexpr ParamSpec svg{.name = "svg",
                               .type = ParamType::text,
                               .doc = "plots per source ({device} is replaced); \"\" for none",
                               .default_string = "{device}.svg"};
inline constexpr ParamSpec layout{
    "layout",
    ParamType::choice,
    "",
    0,
    0,
    0,
    layout_choices,
    "JSON layout: a run with its sources and lanes, or one object per column (one source)"};
inline constexpr ParamSpec baseline{
    "baseline",
    ParamType::choice,
    "",
    0,
    0,
    0,
    baseline_choices,
    "run the paper's AR(1) Kalman baseline on each raw lane for comparison, or not"};
inline constexpr ParamSpec zoom{"zoom", ParamType::real,
                                "s",    0.01,
                                1e6,    5,
                                {},     "length of the close-up plot after the prior window"};
inline constexpr const ParamSpec* all[] = {&path,   &json,     &markdown, &svg,
                                           &layout, &baseline, &zoom};
}  // namespace report_params

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string replace_all(const std::string& s, const std::string& key, const std::string& value) {
  return expand_path_part(s, key.substr(1, key.size() - 2), value);
}

nlohmann::json num(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

// Everything the report keeps of one lane while the run goes on.
struct LaneAccount {
  LaneInfo info;
  double dt = kNaN;
  std::uint64_t rows = 0, prior = 0, held = 0, skipped = 0, missing = 0;
  RunningStats raw, comp, base, prior_stats;
  std::vector<double> prior_raw;  // for the AR(1) baseline's fit, until the window completes
  std::optional<Ar1Kalman> baseline;
  std::optional<StreamingAllan> allan_raw, allan_comp;
  double angle_raw = 0, angle_comp = 0, last_raw = kNaN, last_comp = kNaN;
  Envelope env_raw, env_comp;
  std::vector<double> zt, zraw, zcomp, zbase;  // the close-up after the prior window
  std::size_t zoom_samples = 500;
  std::uint64_t evaluated = 0;
  double last_t = kNaN;  // the time of the row before
};

class ReportSink final : public Sink {
  // The report's folder: {pipeline} replaced, relative to the pipeline's output folder.
  static std::filesystem::path folder(const ParamValues& v, const SinkContext& ctx) {
    std::filesystem::path dir =
        replace_all(v.text(report_params::path), "{pipeline}", ctx.pipeline);
    return dir.is_relative() && !ctx.base_dir.empty() ? ctx.base_dir / dir : dir;
  }

 public:
  ReportSink(const ParamValues& v, const SinkContext& ctx)
      : ctx_(ctx),
        dir_(folder(v, ctx)),
        json_(v.text(report_params::json)),
        markdown_(v.text(report_params::markdown)),
        svg_(v.text(report_params::svg)),
        by_column_(v.choice(report_params::layout) == 1),
        baseline_(v.choice(report_params::baseline) == 0),
        zoom_seconds_(v.number(report_params::zoom)) {}

  std::vector<std::filesystem::path> outputs_for(const RunInfo& run) const override {
    std::vector<std::filesystem::path> out;
    if (!json_.empty()) out.push_back(where(json_));
    if (!markdown_.empty()) out.push_back(where(markdown_));
    if (!svg_.empty()) {
      for (const Source* s : run.sources) {
        out.push_back(where(replace_all(svg_, "{device}", s->device())));
      }
    }
    return out;
  }

  void begin(const RunInfo& run) override {
    run_ = run;
    if (by_column_ && run.sources.size() != 1) {
      throw Error("report layout: columns needs exactly one source, the pipeline has " +
                  std::to_string(run.sources.size()));
    }
    // Open every output now, so that a path that cannot be written fails before any work.
    if (!json_.empty()) json_file_ = open(json_);
    if (!markdown_.empty()) md_file_ = open(markdown_);
    if (!svg_.empty()) {
      for (const Source* s : run.sources)
        svg_files_.push_back(open(replace_all(svg_, "{device}", s->device())));
    }
    for (const LaneInfo& l : run.lanes) {
      LaneAccount a;
      a.info = l;
      lanes_.push_back(std::move(a));
    }
  }

  void write(const Chunk& chunk, std::span<const LaneModel* const> models) override {
    const auto& ids = run_.lanes_of_source[chunk.source];
    for (std::size_t k = 0; k < ids.size(); ++k) {
      LaneAccount& a = lanes_[ids[k]];
      for (std::size_t i = 0; i < chunk.rows(); ++i) {
        const Sample& s = chunk.lanes[k][i];
        ++a.rows;
        // The row's time; where a stamp could not be read, one sample period after the last.
        double t;
        if (i < chunk.time.size() && std::isfinite(chunk.time[i])) {
          t = chunk.time[i];
        } else if (std::isfinite(a.last_t) && std::isfinite(chunk.period)) {
          t = a.last_t + chunk.period;
        } else {
          t = std::isfinite(chunk.period) ? static_cast<double>(chunk.first_row + i) * chunk.period
                                          : static_cast<double>(chunk.first_row + i);
        }
        a.last_t = t;
        if (s.flags & Sample::skipped) {
          ++a.skipped;
          continue;
        }
        if (s.flags & Sample::prior) {
          ++a.prior;
          a.prior_stats.add(s.raw);
          if (baseline_) a.prior_raw.push_back(s.raw);
          continue;
        }
        if (a.evaluated == 0 && a.missing == 0 && !std::isfinite(a.dt)) {
          // The first sample after the prior window: the sample period is known by now (the
          // source settles it on the first steps), so the figures that need it start here.
          a.dt = chunk.period;
          if (std::isfinite(a.dt) && a.dt > 0) {
            a.allan_raw.emplace(a.dt);
            a.allan_comp.emplace(a.dt);
            a.zoom_samples = static_cast<std::size_t>(std::llround(zoom_seconds_ / a.dt));
          }
        }
        if (baseline_ && !a.baseline && a.prior_raw.size() >= 3) {
          try {
            a.baseline.emplace(Ar1Kalman::from_prior(a.prior_raw));
          } catch (const Error&) {
            // a prior the baseline cannot fit (constant): no baseline for this lane
          }
          a.prior_raw.clear();
          a.prior_raw.shrink_to_fit();
        }
        if (s.flags & Sample::held) ++a.held;
        if (s.flags & Sample::missing) {
          ++a.missing;
          if (a.baseline) a.baseline->predict_only();
          continue;
        }
        const double out = output_of(s, models[k]);
        const double b = a.baseline ? a.baseline->update(s.raw) : kNaN;
        ++a.evaluated;
        a.raw.add(s.raw);
        a.comp.add(out);
        if (a.baseline) a.base.add(b);
        if (a.allan_raw) {
          a.allan_raw->add(s.raw);
          a.allan_comp->add(out);
          const double bias = a.prior_stats.mean();
          if (std::isfinite(a.last_raw)) {
            a.angle_raw += 0.5 * (s.raw + a.last_raw - 2 * bias) * a.dt;
            a.angle_comp += 0.5 * (out + a.last_comp - 2 * bias) * a.dt;
          }
          a.last_raw = s.raw;
          a.last_comp = out;
        }
        a.env_raw.add(t, s.raw);
        a.env_comp.add(t, out);
        if (a.zt.size() < a.zoom_samples) {
          a.zt.push_back(t);
          a.zraw.push_back(s.raw);
          a.zcomp.push_back(out);
          a.zbase.push_back(b);
        }
      }
    }
  }

  void finish(const RunSummary& summary) override {
    // A run that failed before it compensated a single sample leaves no output: its error
    // message says all there is to say.
    std::uint64_t evaluated = 0;
    for (const LaneAccount& a : lanes_) evaluated += a.evaluated + a.missing;
    if (summary.status == RunSummary::Status::failed && evaluated == 0) {
      if (json_file_) json_file_->abandon();
      if (md_file_) md_file_->abandon();
      for (auto& f : svg_files_) f->abandon();
      return;
    }
    // Outputs are written with what the run got to, whatever its end; each is completed before
    // an error is passed on.
    std::string error;
    auto put = [&](std::unique_ptr<AtomicFile>& f, const std::string& text) {
      try {
        f->write(text);
        f->commit();
        outputs_.push_back(f->path());
      } catch (const std::exception& e) {
        if (error.empty()) error = e.what();
      }
    };
    if (json_file_) put(json_file_, json_report(summary).dump(2) + "\n");
    if (md_file_) put(md_file_, markdown_report(summary));
    for (std::size_t s = 0; s < svg_files_.size(); ++s) put(svg_files_[s], plots(s));
    summary_ = text_summary(summary);
    if (!error.empty()) throw std::runtime_error(error);
  }

  std::vector<std::string> outputs() const override { return outputs_; }
  std::string summary() const override { return summary_; }

 private:
  std::filesystem::path where(const std::string& name) const {
    std::filesystem::path p(name);
    return p.is_relative() ? dir_ / p : p;
  }

  std::unique_ptr<AtomicFile> open(const std::string& name) {
    const std::filesystem::path p = where(name);
    make_parent_dirs(p.string());
    return std::make_unique<AtomicFile>(p.string());
  }

  struct Figures {
    AllanDeviation raw, comp;
    double raw_arw = kNaN, comp_arw = kNaN, raw_bi = kNaN, comp_bi = kNaN;
  };
  Figures figures(const LaneAccount& a) const {
    Figures f;
    if (a.allan_raw) {
      f.raw = a.allan_raw->result();
      f.comp = a.allan_comp->result();
      f.raw_arw = angle_random_walk(f.raw);
      f.comp_arw = angle_random_walk(f.comp);
      f.raw_bi = bias_instability(f.raw);
      f.comp_bi = bias_instability(f.comp);
    }
    return f;
  }

  static std::string status_text(const RunSummary& s) {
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

  // The samples the filter judged as motion (adaptive: motion or rest_level), or -1 when it
  // does not judge.
  static long long motion_samples(const LaneModel* m) {
    if (!m || !m->akf || !lets_motion_through(m->akf->options().adaptive)) return -1;
    return static_cast<long long>(m->akf->motion_samples());
  }
  static std::string motion_text(const LaneModel* m) {
    const long long n = motion_samples(m);
    return n < 0 ? "-" : std::to_string(n);
  }

  // What the std ratio can say on a lane. A rule that outputs the rest level at rest drives it
  // towards 0 whatever the drift. On a prior that is near white (|phi| < 0.3 for its AR(1)
  // coefficient: the one-step prediction explains under 9% of the variance) a Kalman filter
  // mostly pulls each sample towards its prediction, so the ratio is about its gain and tells
  // nothing of drift. "" when the lane has no AR(1) fit to read phi from.
  static std::string ratio_meaning(const LaneAccount& a, const LaneModel* m) {
    if (m && m->akf && m->akf->options().adaptive == "rest_level")
      return "rest level output at rest: the ratio says nothing of drift";
    double phi = kNaN;
    if (a.baseline) {
      phi = a.baseline->fit().phi;
    } else if (m) {
      const auto it = m->figures.find("ar1_phi");
      if (it != m->figures.end()) phi = it->second;
    }
    if (std::isnan(phi)) return "";
    if (std::abs(phi) < 0.3)
      return "ratio ~ gain; drift not identifiable (phi " + driftflow::fmt(phi, 2) + ")";
    return "correlated noise: read the Allan deviation at long cluster times (phi " +
           driftflow::fmt(phi, 2) + ")";
  }

  nlohmann::json lane_json(std::size_t L, const RunSummary& summary) const {
    const LaneAccount& a = lanes_[L];
    const LaneModel* m = L < summary.models.size() ? summary.models[L].get() : nullptr;
    const SourceFaults* sf =
        a.info.source < summary.faults.size() ? &summary.faults[a.info.source] : nullptr;
    const Figures f = figures(a);
    nlohmann::json o;
    o["lane"] = a.info.name;
    o["device"] = a.info.device;
    o["column"] = a.info.column;
    // The unit of every figure here: the lane's, the column's divided by its source's scale
    // (the csv sink writes <column>_comp in the column's own unit).
    const double scale =
        a.info.source < run_.sources.size() ? run_.sources[a.info.source]->scale() : 1.0;
    o["scale"] = scale;
    o["unit"] = scale == 1.0 ? "the column's"
                             : "the column's divided by scale; the csv's _comp is in the column's";
    o["n_rows"] = a.rows;
    o["n_prior"] = a.prior;
    o["n_evaluated"] = a.evaluated;
    o["n_held"] = a.held;
    o["n_skipped"] = a.skipped;
    o["n_missing"] = a.missing;
    // Passed through as motion: counted among n_evaluated, their output is the measurement.
    if (const long long n = motion_samples(m); n >= 0) {
      o["motion_samples"] = n;
      o["motion_episodes"] = m->akf->motion_episodes();
    } else {
      o["motion_samples"] = nullptr;
      o["motion_episodes"] = nullptr;
    }
    if (sf && a.info.index < sf->lanes.size()) {
      o["bad_rows"] = sf->lanes[a.info.index].bad_rows;
      o["first_bad_rows"] = sf->lanes[a.info.index].first_bad;
    }
    if (sf) {  // the lane's time stamps are its source's
      o["time_backwards"] = sf->time_backwards;
      o["time_jumps"] = sf->time_jumps;
      o["time_unreadable"] = sf->time_unreadable;
    }
    o["raw_std"] = num(a.raw.std_dev());
    o["comp_std"] = num(a.comp.std_dev());
    o["ratio"] = num(a.comp.std_dev() / a.raw.std_dev());
    if (const std::string meaning = ratio_meaning(a, m); !meaning.empty())
      o["ratio_meaning"] = meaning;
    o["ar1_std"] = num(a.baseline ? a.base.std_dev() : kNaN);
    o["ar1_ratio"] = num(a.baseline ? a.base.std_dev() / a.raw.std_dev() : kNaN);
    if (a.baseline) {
      o["ar1_phi"] = a.baseline->fit().phi;
      o["ar1_w"] = a.baseline->fit().w;
    }
    auto figure = [&](const char* key) {
      if (!m) return nlohmann::json();
      const auto it = m->figures.find(key);
      return it == m->figures.end() ? nlohmann::json() : num(it->second);
    };
    o["tau"] = m && m->tau ? nlohmann::json(m->tau) : nlohmann::json();
    o["m"] = m && m->m ? nlohmann::json(m->m) : nlohmann::json();
    o["l"] = m && m->l ? nlohmann::json(m->l) : nlohmann::json();
    o["q"] = figure("q");
    o["r"] = figure("r");
    o["tau_w"] = figure("tau_w");
    o["m_unclamped"] = figure("m_unclamped");
    o["t_max"] = figure("t_max");  // the C-C range used: given, or derived from the prior
    o["clipped_in_prior"] = figure("clipped");
    // Every figure the lane's stages published, plugins' included, under their own names.
    nlohmann::json figs = nlohmann::json::object();
    if (m) {
      for (const auto& [key, value] : m->figures) figs[key] = num(value);
    }
    o["figures"] = figs;
    o["warnings"] = m ? m->warnings : std::vector<std::string>{};
    o["seconds"] = L < summary.lane_seconds.size() ? summary.lane_seconds[L] : 0.0;
    if (a.allan_raw) {
      nlohmann::json al;
      al["dt_s"] = a.dt;
      al["tau_s"] = f.raw.tau;
      al["raw_adev"] = f.raw.adev;
      al["comp_adev"] = f.comp.adev;
      al["raw_arw"] = num(f.raw_arw);
      al["comp_arw"] = num(f.comp_arw);
      al["raw_bias_instability"] = num(f.raw_bi);
      al["comp_bias_instability"] = num(f.comp_bi);
      al["raw_angle_end"] = num(a.angle_raw);
      al["comp_angle_end"] = num(a.angle_comp);
      al["units"] =
          "adev and bias instability in the lane's units; arw in units * s^0.5; angles in "
          "units * s, integrated after the prior window with the prior mean as bias";
      o["allan"] = al;
    } else {
      o["allan"] = nullptr;
    }
    return o;
  }

  static nlohmann::json faults_json(const SourceFaults& f) {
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
    o["truncated"] = f.truncated;
    return o;
  }

  nlohmann::json json_report(const RunSummary& summary) const {
    if (by_column_) {
      // One object per column of the one source, the layout of `driftflow filter --report`.
      nlohmann::json j = nlohmann::json::object();
      for (std::size_t L = 0; L < lanes_.size(); ++L) {
        nlohmann::json o = lane_json(L, summary);
        o["status"] = status_text(summary);
        o["error"] = summary.error.empty() ? nlohmann::json() : nlohmann::json(summary.error);
        if (!summary.faults.empty()) {
          o["faults"] = faults_json(summary.faults[0]);
          o["truncated"] = summary.faults[0].truncated;
        }
        j[lanes_[L].info.column] = o;
      }
      return j;
    }
    nlohmann::json j;
    j["pipeline"] = run_.pipeline;
    j["status"] = status_text(summary);
    j["error"] = summary.error.empty() ? nlohmann::json() : nlohmann::json(summary.error);
    j["seconds"] = summary.seconds;
    j["n_min"] = run_.n_min;
    j["stages"] = run_.stages;
    j["plugins"] = run_.plugins;
    j["sources"] = nlohmann::json::array();
    for (std::size_t s = 0; s < run_.sources.size(); ++s) {
      nlohmann::json o;
      o["device"] = run_.sources[s]->device();
      o["input"] = run_.sources[s]->where();
      // Rows that passed every stage and reached the sinks.
      o["rows"] = s < summary.rows_written.size() ? summary.rows_written[s] : 0;
      // Rows the source gave; more than "rows" only for a run that stopped or failed before it
      // wrote them all.
      o["rows_read"] = s < summary.rows_read.size() ? summary.rows_read[s] : 0;
      if (s < summary.faults.size()) o["faults"] = faults_json(summary.faults[s]);
      j["sources"].push_back(o);
    }
    j["lanes"] = nlohmann::json::object();
    for (std::size_t L = 0; L < lanes_.size(); ++L)
      j["lanes"][lanes_[L].info.name] = lane_json(L, summary);
    return j;
  }

  std::string markdown_report(const RunSummary& summary) const {
    std::ostringstream o;
    o << "# Pipeline " << run_.pipeline << "\n\n";
    o << "Run " << status_text(summary) << " in " << fmt(summary.seconds, 3) << " s";
    if (!summary.error.empty()) o << ": " << summary.error;
    o << ". Prior window: " << run_.n_min << " samples per lane. Stages:";
    if (run_.stages.empty()) o << " none (outputs are the raw values)";
    for (std::size_t i = 0; i < run_.stages.size(); ++i)
      o << (i ? " ->" : "") << " " << run_.stages[i];
    o << ".";
    for (const std::string& p : run_.plugins) o << " Loaded " << p << ".";
    o << "\n\n";
    o << "## Standard deviation after the prior window\n\n"
      << "| lane | samples | raw std | compensated std | ratio | AR(1) KF std | AR(1) ratio | tau "
         "| m | l | motion | what the ratio says |\n"
      << "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (std::size_t L = 0; L < lanes_.size(); ++L) {
      const LaneAccount& a = lanes_[L];
      const LaneModel* m = L < summary.models.size() ? summary.models[L].get() : nullptr;
      o << "| " << a.info.name << " | " << a.evaluated << " | " << fmt(a.raw.std_dev()) << " | "
        << fmt(a.comp.std_dev()) << " | " << fmt(a.comp.std_dev() / a.raw.std_dev(), 3) << " | "
        << (a.baseline ? fmt(a.base.std_dev()) : "-") << " | "
        << (a.baseline ? fmt(a.base.std_dev() / a.raw.std_dev(), 3) : "-") << " | "
        << (m && m->tau ? std::to_string(m->tau) : "-") << " | "
        << (m && m->m ? std::to_string(m->m) : "-") << " | "
        << (m && m->l ? std::to_string(m->l) : "-") << " | " << motion_text(m) << " | "
        << ratio_meaning(a, m) << " |\n";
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
    bool any_allan = false;
    for (const LaneAccount& a : lanes_) any_allan = any_allan || a.allan_raw.has_value();
    if (any_allan) {
      o << "## Allan deviation\n\n"
        << "| lane | sample period (s) | ARW raw | ARW compensated | bias instability raw | bias "
           "instability compensated | angle raw | angle compensated |\n"
        << "|---|---|---|---|---|---|---|---|\n";
      for (const LaneAccount& a : lanes_) {
        if (!a.allan_raw) continue;
        const Figures f = figures(a);
        o << "| " << a.info.name << " | " << fmt(a.dt) << " | " << fmt(f.raw_arw) << " | "
          << fmt(f.comp_arw) << " | " << fmt(f.raw_bi) << " | " << fmt(f.comp_bi) << " | "
          << fmt(a.angle_raw) << " | " << fmt(a.angle_comp) << " |\n";
      }
      o << "\nOverlapping Allan deviation of the rate after the prior window (IEEE Std 952). "
           "Angle random walk: the slope -1/2 line read at a cluster time of 1 s, in the lane's "
           "units times s^0.5 (for deg/s, times 60 gives deg/sqrt(h)). Bias instability: the "
           "minimum of the curve divided by 0.664, in the lane's units. Angle: the rate "
           "integrated over the evaluated samples with the prior mean as bias, in the lane's "
           "units times s; at rest it should stay near zero.\n\n";
    }
    if (!svg_.empty()) {
      for (const Source* s : run_.sources) {
        const std::string name =
            std::filesystem::path(replace_all(svg_, "{device}", s->device())).filename().string();
        o << "![" << s->device() << "](" << name << ")\n\n";
      }
    }
    o << "## Inputs and faults\n\n";
    for (std::size_t s = 0; s < run_.sources.size(); ++s) {
      const SourceFaults& f = s < summary.faults.size() ? summary.faults[s] : SourceFaults{};
      o << "- " << run_.sources[s]->device() << " (" << run_.sources[s]->where()
        << "): " << (s < summary.rows_written.size() ? summary.rows_written[s] : 0)
        << " rows through the stages";
      if (s < summary.rows_read.size() && s < summary.rows_written.size() &&
          summary.rows_read[s] > summary.rows_written[s]) {
        o << " (" << summary.rows_read[s] << " read: the run ended before "
          << summary.rows_read[s] - summary.rows_written[s] << " of them were written)";
      }
      std::uint64_t bad = 0;
      for (const LaneFaults& l : f.lanes) bad += l.bad_rows;
      o << "; " << bad << " bad cells";
      o << "; time stamps: " << f.time_backwards << " not increasing, " << f.time_jumps
        << " jumps, " << f.time_unreadable << " unreadable";
      if (f.blank_lines) o << "; " << f.blank_lines << " blank lines";
      if (f.comment_lines) o << "; " << f.comment_lines << " comment lines";
      if (f.garbage_lines) o << "; " << f.garbage_lines << " lines that did not parse";
      if (f.dropped_lines) {
        o << "; " << f.dropped_lines
          << " lines dropped whole (cut by opening or losing the device, "
          << "or left unread by a stop)";
      }
      if (f.reopens) {
        char away[32];
        std::snprintf(away, sizeof away, "%.3g", f.away_s);
        o << "; reopened " << f.reopens << " times (away " << away << " s in all)";
      }
      o << "\n";
    }
    std::vector<std::string> warnings;
    for (std::size_t L = 0; L < lanes_.size(); ++L) {
      const LaneModel* m = L < summary.models.size() ? summary.models[L].get() : nullptr;
      if (!m) continue;
      for (const std::string& w : m->warnings) warnings.push_back(lanes_[L].info.name + ": " + w);
    }
    if (!warnings.empty()) {
      o << "\n## Warnings\n\n";
      for (const std::string& w : warnings) o << "- " << w << "\n";
    }
    return o.str();
  }

  // The paper-style table, and the Allan figures, as aligned text.
  std::string text_summary(const RunSummary& summary) const {
    std::vector<std::string> head = {
        by_column_ ? "column" : "lane", "raw std", "comp std", "ratio", "tau", "m", "l", "motion"};
    if (baseline_) head.insert(head.end(), {"AR(1) std", "AR(1) ratio"});
    Table t(head);
    std::uint64_t missing = 0, held = 0, skipped = 0;
    for (std::size_t L = 0; L < lanes_.size(); ++L) {
      const LaneAccount& a = lanes_[L];
      const LaneModel* m = L < summary.models.size() ? summary.models[L].get() : nullptr;
      std::vector<std::string> row = {by_column_ ? a.info.column : a.info.name,
                                      driftflow::fmt(a.raw.std_dev()),
                                      driftflow::fmt(a.comp.std_dev()),
                                      driftflow::fmt(a.comp.std_dev() / a.raw.std_dev(), 3),
                                      m && m->tau ? std::to_string(m->tau) : "-",
                                      m && m->m ? std::to_string(m->m) : "-",
                                      m && m->l ? std::to_string(m->l) : "-",
                                      motion_text(m)};
      if (baseline_) {
        row.push_back(a.baseline ? driftflow::fmt(a.base.std_dev()) : "-");
        row.push_back(a.baseline ? driftflow::fmt(a.base.std_dev() / a.raw.std_dev(), 3) : "-");
      }
      t.add(row);
      missing += a.missing;
      held += a.held;
      skipped += a.skipped;
    }
    std::string out = t.str();
    // What the ratio says, once per kind of lane.
    std::map<std::string, std::string> meanings;
    for (std::size_t L = 0; L < lanes_.size(); ++L) {
      const LaneModel* m = L < summary.models.size() ? summary.models[L].get() : nullptr;
      const std::string meaning = ratio_meaning(lanes_[L], m);
      if (meaning.empty()) continue;
      // Grouped by the text before its figures, so lanes with different phi share a line.
      const std::string kind = meaning.substr(0, meaning.find(" ("));
      std::string& names = meanings[kind];
      names +=
          (names.empty() ? "" : ", ") + (by_column_ ? lanes_[L].info.column : lanes_[L].info.name);
    }
    for (const auto& [kind, names] : meanings) out += "ratio, " + names + ": " + kind + "\n";
    bool any = false;
    Table al({by_column_ ? "column" : "lane", "dt (s)", "ARW raw", "ARW comp", "bias inst. raw",
              "bias inst. comp", "angle raw", "angle comp"});
    for (const LaneAccount& a : lanes_) {
      if (!a.allan_raw) continue;
      any = true;
      const Figures f = figures(a);
      al.add({by_column_ ? a.info.column : a.info.name, driftflow::fmt(a.dt),
              driftflow::fmt(f.raw_arw), driftflow::fmt(f.comp_arw), driftflow::fmt(f.raw_bi),
              driftflow::fmt(f.comp_bi), driftflow::fmt(a.angle_raw),
              driftflow::fmt(a.angle_comp)});
    }
    if (any) {
      out +=
          "\nAllan deviation (ARW in units * s^0.5, bias instability in units) and the angle "
          "integrated after the prior window, bias = prior mean (units * s)\n" +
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

  std::string plots(std::size_t s) const {
    static const char* colors[] = {"#1f77b4", "#d62728", "#2ca02c",
                                   "#9467bd", "#ff7f0e", "#8c564b"};
    std::vector<plot::Panel> panels;
    const auto& ids = run_.lanes_of_source[s];
    for (std::size_t k = 0; k < ids.size(); ++k) {
      const LaneAccount& a = lanes_[ids[k]];
      const char* color = colors[k % 6];
      const std::string time_label = std::isfinite(a.dt) ? "time (s)" : "row";
      // The lanes' unit: the column's, or the column's divided by its source's scale.
      const double scale = run_.sources[a.info.source]->scale();
      const std::string unit = scale == 1.0 ? a.info.column : a.info.column + " / " + fmt(scale, 6);
      plot::Panel over;
      over.title = a.info.name + ": the whole run after the prior window (min and max)";
      over.x_label = time_label;
      over.y_label = unit;
      // Each envelope a band between its minimum and maximum, the compensated one over the raw
      // one and half transparent, so that neither hides the other.
      auto band = [&](const Envelope& e, const std::string& label, const std::string& c) {
        plot::Series b{label, {}, {}, c};
        for (const auto& k : e.buckets()) {
          b.x.push_back(k.t);
          b.y.push_back(k.hi);
          b.y_lo.push_back(k.lo);
        }
        over.series.push_back(std::move(b));
      };
      band(a.env_raw, "raw", "#aaaaaa");
      band(a.env_comp, "compensated", color);
      panels.push_back(std::move(over));

      plot::Panel zoom;
      zoom.title =
          a.info.name + ": the first " + fmt(zoom_seconds_, 3) + " s after the prior window";
      zoom.x_label = time_label;
      zoom.y_label = unit;
      // The dashed baseline last, on top: where it follows the compensated curve its dashes
      // still show it.
      zoom.series.push_back({"raw", a.zt, a.zraw, "#aaaaaa"});
      zoom.series.push_back({"compensated", a.zt, a.zcomp, color});
      if (a.baseline) zoom.series.push_back({"AR(1) KF", a.zt, a.zbase, "#ff7f0e", true});
      panels.push_back(std::move(zoom));

      plot::Panel al;
      al.title = a.info.name + ": Allan deviation";
      al.x_label = "cluster time (s)";
      al.y_label = "Allan deviation (" + unit + ")";
      al.log_x = al.log_y = true;
      const Figures f = figures(a);
      if (!f.raw.tau.empty()) {
        al.series.push_back({"raw", f.raw.tau, f.raw.adev, "#777777", true});
        al.series.push_back({"compensated", f.comp.tau, f.comp.adev, color});
        const double t0 = f.raw.tau.front(), t1 = f.raw.tau.back();
        // The slope -1/2 line through the raw ARW point, and the bias-instability floors.
        if (std::isfinite(f.raw_arw)) {
          al.series.push_back({"ARW (slope -1/2)",
                               {t0, t1},
                               {f.raw_arw / std::sqrt(t0), f.raw_arw / std::sqrt(t1)},
                               "#333333",
                               false,
                               true});
        }
        const double k = std::sqrt(2.0 * std::log(2.0) / M_PI);
        if (std::isfinite(f.raw_bi)) {
          al.series.push_back({"bias inst. floor raw",
                               {t0, t1},
                               {k * f.raw_bi, k * f.raw_bi},
                               "#777777",
                               false,
                               true});
        }
        if (std::isfinite(f.comp_bi)) {
          al.series.push_back({"bias inst. floor comp",
                               {t0, t1},
                               {k * f.comp_bi, k * f.comp_bi},
                               color,
                               false,
                               true});
        }
      }
      panels.push_back(std::move(al));
    }
    return plot::render_svg(
        run_.pipeline + ": " + run_.sources[s]->device() + " (" + run_.sources[s]->where() + ")",
        panels, 3, 560, 300);
  }

  SinkContext ctx_;
  std::filesystem::path dir_;
  std::string json_, markdown_, svg_;
  bool by_column_ = false, baseline_ = true;
  double zoom_seconds_ = 5;
  RunInfo run_;
  std::vector<LaneAccount> lanes_;
  std::unique_ptr<AtomicFile> json_file_, md_file_;
  std::vector<std::unique_ptr<AtomicFile>> svg_files_;
  std::vector<std::string> outputs_;
  std::string summary_;
};

}  // namespace

void builtin::register_report(Registry& r) {
  StageType t;
  t.name = "report";
  t.kind = StageKind::sink;
  t.summary = "report.json, report.md and SVG plots: std before and after, Allan deviation, faults";
  t.details =
      "Per lane: the paper's figure (standard deviation after the prior window against raw), "
      "the AR(1) Kalman baseline on the same lane, the overlapping Allan deviation before and "
      "after with angle random walk and bias instability, the integrated angle, bad rows and "
      "time-stamp faults, tau, m, l, q, r and the time spent. All figures are computed as the "
      "samples pass, in memory that does not grow with the run. Plots per source: the whole run "
      "(min/max), a close-up after the prior window, and the Allan deviations with the -1/2 "
      "slope and the bias-instability floors.";
  t.params.assign(std::begin(report_params::all), std::end(report_params::all));
  t.make_sink = [](const ParamValues& v, const SinkContext& ctx) -> std::unique_ptr<Sink> {
    return std::make_unique<ReportSink>(v, ctx);
  };
  r.add(std::move(t));
}

}  // namespace driftflow
