// The report sink: per lane the paper's figure (standard deviation before and after), the AR(1)
// baseline beside it, the Allan deviation with angle random walk and bias instability, the
// angle drift, the faults, and plots; written as report.json, report.md and one SVG per source.
//
// The sink only keeps accounts (report/lane_accumulator.hpp) while the run goes on; at its end one
// RunReport value is made of them (report/report_model.hpp) and each output is a renderer of it
// (report_json.cpp, report_markdown.cpp, report_text.cpp, report_svg.cpp).
#include <filesystem>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include <driftflow/error.hpp>
#include <driftflow/pipeline.hpp>

#include "engine/builtin.hpp"
#include "engine/output_file.hpp"
#include "engine/text.hpp"
#include "report/lane_accumulator.hpp"
#include "report/report_model.hpp"
#include "report/report_params.hpp"
#include "source_file/csv.hpp"

namespace driftflow {

namespace {

std::string replace_all(const std::string& s, const std::string& key, const std::string& value) {
  return expand_path_part(s, key.substr(1, key.size() - 2), value);
}

class ReportSink final : public Sink, public builtin::JsonReport {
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
        by_column_(v.choice_as<ReportLayout>(report_params::layout) == ReportLayout::columns),
        baseline_(v.choice_as<ReportBaseline>(report_params::baseline) == ReportBaseline::ar1),
        zoom_seconds_(v.number(report_params::zoom)),
        allan_max_tau_(v.number(report_params::allan_max_tau)) {}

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
      for (const Source* s : run.sources) {
        const std::string name = replace_all(svg_, "{device}", s->device());
        svg_files_.push_back(open(name));
        svg_names_.push_back(std::filesystem::path(name).filename().string());
      }
    }
    // The Allan analyses' bounds: a file's line count (read once, before the run) and the
    // largest cluster time given (else LaneAccumulator::kMaxClusterSamples samples).
    std::vector<std::uint64_t> rows(run.sources.size(), 0);
    for (std::size_t s = 0; s < run.sources.size(); ++s) {
      const std::filesystem::path in = run.sources[s]->input_path();
      std::error_code ec;
      if (allan_max_tau_ != 0) continue;
      if (const auto* known = dynamic_cast<const builtin::KnownRows*>(run.sources[s])) {
        rows[s] = known->rows_upper_bound();
      } else if (!in.empty() && std::filesystem::is_regular_file(in, ec)) {
        rows[s] = csv::count_lines(in.string());
      }
    }
    for (const LaneInfo& l : run.lanes) {
      report::LaneAccumulator a;
      a.info = l;
      a.expected_rows = rows[l.source];
      a.allan_max_tau_s = allan_max_tau_;
      lanes_.push_back(std::move(a));
    }
  }

  void write(const Chunk& chunk, std::span<const LaneModel* const> models) override {
    const auto& ids = run_.lanes_of_source[chunk.source];
    for (std::size_t k = 0; k < ids.size(); ++k) {
      report::LaneAccumulator& a = lanes_[ids[k]];
      for (std::size_t i = 0; i < chunk.rows(); ++i) {
        const double stamp = i < chunk.time.size() ? chunk.time[i] : report::kNaN;
        a.add(chunk.lanes[k][i], chunk.first_row + i, stamp, chunk.period, models[k],
              zoom_seconds_);
      }
    }
  }

  void finish(const RunSummary& summary) override {
    // A run that failed, or was interrupted, before it compensated a single sample leaves no
    // output: its message says all there is to say.
    std::uint64_t evaluated = 0;
    for (const report::LaneAccumulator& a : lanes_) evaluated += a.evaluated + a.missing;
    if ((summary.status == RunSummary::Status::failed || summary.prior_incomplete) &&
        evaluated == 0) {
      if (json_file_) json_file_->abandon();
      if (md_file_) md_file_->abandon();
      for (auto& f : svg_files_) f->abandon();
      return;
    }
    const report::RunReport r = report::make_run_report(run_, summary, lanes_, by_column_,
                                                        baseline_, zoom_seconds_, svg_names_);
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
    json_text_ = report::render_json(r).dump(2) + "\n";
    if (json_file_) put(json_file_, json_text_);
    if (md_file_) put(md_file_, report::render_markdown(r));
    for (std::size_t s = 0; s < svg_files_.size(); ++s)
      put(svg_files_[s], report::render_svg(r, s));
    summary_ = report::render_text(r);
    if (!error.empty()) throw std::runtime_error(error);
  }

  std::vector<std::string> outputs() const override { return outputs_; }
  std::string summary() const override { return summary_; }
  std::string report_json() const override { return json_text_; }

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

  SinkContext ctx_;
  std::filesystem::path dir_;
  std::string json_, markdown_, svg_;
  bool by_column_ = false, baseline_ = true;
  double zoom_seconds_ = 5;
  double allan_max_tau_ = 0;
  RunInfo run_;
  std::vector<report::LaneAccumulator> lanes_;
  std::unique_ptr<AtomicFile> json_file_, md_file_;
  std::vector<std::unique_ptr<AtomicFile>> svg_files_;
  std::vector<std::string> svg_names_;  // the plots' file names, for report.md
  std::vector<std::string> outputs_;
  std::string summary_;
  std::string json_text_;  // report.json, also when no file is written
};

}  // namespace

StageConfig filter_report(Method method, const std::string& json, const std::string& svg) {
  StageConfig c;
  c.type = builtin_stages().find(StageKind::sink, "report");
  c.values = ParamValues(c.type->params);
  c.values.set(report_params::path, std::string());
  c.values.set(report_params::json, json);
  c.values.set(report_params::markdown, std::string());
  c.values.set(report_params::svg, svg);
  c.values.set(report_params::layout, static_cast<double>(ReportLayout::columns));
  const ReportBaseline baseline =
      method == Method::akf_psr ? ReportBaseline::ar1 : ReportBaseline::none;
  c.values.set(report_params::baseline, static_cast<double>(baseline));
  return c;
}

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
  // The AR(1) baseline is a lane branch, an estimator run by the engine like any stage; the
  // report only reads its output (Sample::baseline) and its fit (LaneBranch).
  t.lane_branch = [](const ParamValues& v) -> std::string {
    return v.choice_as<ReportBaseline>(report_params::baseline) == ReportBaseline::ar1 ? "ar1_kf"
                                                                                       : "";
  };
  r.add(std::move(t));
}

}  // namespace driftflow
