// driftflow filter: each named column is one lane, compensated on its own; all lanes run in
// parallel. The output holds every input row unchanged plus one <name>_comp column per lane.
#include <chrono>
#include <cmath>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <driftflow/compensator.hpp>
#include <driftflow/error.hpp>
#include <driftflow/metrics.hpp>

#include "app_util.hpp"
#include "commands.hpp"
#include "input.hpp"
#include "source_file/csv.hpp"
#include "svg_plot.hpp"

namespace driftflow::cli {

namespace {

// The filter's flags, each from its parameter declaration. The clip's `apply` is --clip-apply
// here, where it sits beside other stages' parameters.
void add_compensator_flags(ParamFlags& f, CLI::App& app) {
  f.add(app, compensator_params::method);
  f.add(app, compensator_params::n_min);
  f.add(app, neighbour_params::n_max);
  f.add(app, neighbour_params::tau);
  f.add(app, neighbour_params::m);
  f.add(app, neighbour_params::l);
  f.add(app, akf_params::transition);
  f.add(app, akf_params::adaptive);
  f.add(app, outlier_clip_params::apply, "clip-apply");
  f.add(app, outlier_clip_params::k_sigma);
  f.add(app, akf_params::q);
  f.add(app, akf_params::r);
  f.add(app, akf_params::p0);
  f.add_all(app, cc_params::all);
  f.add(app, neighbour_params::theiler);
  f.add(app, neighbour_params::search);
  f.add(app, akf_params::ridge);
  f.add(app, akf_params::b);
  f.add(app, akf_params::r_bound);
}

// The parameters of AKF-PSR alone; with --method ar1-kf they would be silently ignored.
constexpr const ParamSpec* kAkfOnly[] = {&neighbour_params::n_max,
                                         &neighbour_params::tau,
                                         &neighbour_params::m,
                                         &neighbour_params::l,
                                         &akf_params::transition,
                                         &akf_params::adaptive,
                                         &outlier_clip_params::apply,
                                         &outlier_clip_params::k_sigma,
                                         &akf_params::q,
                                         &akf_params::r,
                                         &akf_params::p0,
                                         &cc_params::t_max,
                                         &cc_params::tau_rule,
                                         &cc_params::m_rule,
                                         &cc_params::m_max,
                                         &neighbour_params::theiler,
                                         &neighbour_params::search,
                                         &akf_params::ridge,
                                         &akf_params::b,
                                         &akf_params::r_bound};

CompensatorOptions compensator_options(const ParamFlags& f) {
  CompensatorOptions o;
  o.method = f.choice_as<Method>(compensator_params::method);
  o.n_min = f.integer(compensator_params::n_min);
  o.n_max = f.integer(neighbour_params::n_max);
  o.tau = f.integer(neighbour_params::tau);
  o.m = f.integer(neighbour_params::m);
  o.l = f.integer(neighbour_params::l);
  o.transition = f.choice_as<Transition>(akf_params::transition);
  o.adaptive = f.choice_as<Adaptive>(akf_params::adaptive);
  o.clip_apply = f.choice_as<ClipApply>(outlier_clip_params::apply);
  o.k_sigma = f.number(outlier_clip_params::k_sigma);
  o.q = f.number(akf_params::q);
  o.r = f.number(akf_params::r);
  o.p0 = f.number(akf_params::p0);
  o.t_max = f.integer(cc_params::t_max);
  o.tau_rule = f.choice_as<TauRule>(cc_params::tau_rule);
  o.m_rule = f.choice_as<MRule>(cc_params::m_rule);
  o.m_max = f.integer(cc_params::m_max);
  o.theiler = f.integer(neighbour_params::theiler);
  o.search = f.choice_as<NeighbourSearch>(neighbour_params::search);
  o.ridge = f.number(akf_params::ridge);
  o.b = f.number(akf_params::b);
  o.r_bound = f.number(akf_params::r_bound);
  // The cross-field rules, with the flags' names.
  if (o.method == Method::ar1_kf) {
    for (const ParamSpec* p : kAkfOnly) {
      if (f.given(*p)) throw Error(f.flag(*p) + " applies to --method akf-psr only");
    }
  }
  if (o.method == Method::akf_psr && (o.tau == 0 || o.m == 0)) check_cc_fits(o.n_min, o.t_max);
  if (o.n_max != 0 && o.n_max < o.n_min) {
    throw Error("--n-max " + std::to_string(o.n_max) + " must be at least --n-min " +
                std::to_string(o.n_min));
  }
  if (o.l != 0 && o.m != 0 && o.l <= o.m + 1) {
    throw Error("--l " + std::to_string(o.l) + " must be greater than m + 1 = " +
                std::to_string(o.m + 1) + " (the paper's condition on the neighbours)");
  }
  validate(o);
  return o;
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    while (!item.empty() && item.front() == ' ') item.erase(0, 1);
    while (!item.empty() && item.back() == ' ') item.pop_back();
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

struct Lane {
  std::string column;
  std::vector<double> comp;      // per row
  std::vector<double> baseline;  // AR(1) Kalman per row, when the method is akf-psr
  std::optional<Compensator> compensator;
  std::optional<Ar1Fit> ar1_fit;  // the AR(1) model of the raw prior (either method)
  double seconds = 0;
  std::string error;                    // empty when the lane ran to the end
  std::optional<std::uint64_t> sample;  // the sample the error names
};

// The figures of one lane over the rows after the prior window where raw is finite.
struct Figures {
  std::size_t n_eval = 0, n_nonfinite = 0;
  double raw_std = NAN, comp_std = NAN, ar1_std = NAN;
  std::optional<AllanDeviation> raw_adev, comp_adev;
  double raw_arw = NAN, comp_arw = NAN, raw_bi = NAN, comp_bi = NAN;
  double raw_angle = NAN, comp_angle = NAN;
};

Figures figures(const Lane& lane, const std::vector<double>& raw, std::size_t n_prior,
                std::optional<double> dt) {
  Figures f;
  std::vector<double> r, c, b;
  for (std::size_t i = n_prior; i < raw.size(); ++i) {
    if (!std::isfinite(raw[i])) {
      ++f.n_nonfinite;
      continue;
    }
    r.push_back(raw[i]);
    c.push_back(lane.comp[i]);
    if (!lane.baseline.empty()) b.push_back(lane.baseline[i]);
  }
  f.n_eval = r.size();
  f.raw_std = sample_std(r);
  f.comp_std = sample_std(c);
  if (!b.empty()) f.ar1_std = sample_std(b);
  // The Allan deviation and the angle need an unbroken series.
  if (dt && f.n_nonfinite == 0 && r.size() >= 3) {
    f.raw_adev = allan_deviation(r, *dt);
    f.comp_adev = allan_deviation(c, *dt);
    f.raw_arw = angle_random_walk(*f.raw_adev);
    f.comp_arw = angle_random_walk(*f.comp_adev);
    f.raw_bi = bias_instability(*f.raw_adev);
    f.comp_bi = bias_instability(*f.comp_adev);
    // Bias = the prior mean, the estimate available when compensation starts.
    const double bias = mean(std::span<const double>(raw.data(), n_prior));
    f.raw_angle = integrate_angle(r, *dt, bias).back();
    f.comp_angle = integrate_angle(c, *dt, bias).back();
  }
  return f;
}

nlohmann::json json_number(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nullptr;
}

}  // namespace

void FilterCommand::setup(CLI::App& app) {
  app.description(
      "Compensate the random drift of gyro columns, each column one lane filtered on its own, "
      "with AKF-PSR (or its AR(1) Kalman baseline). The first n-min rows of each lane are its "
      "prior window: they are copied unchanged and fit the model (clip, normalisation, C-C "
      "estimate of tau and m, noise levels); every later row is compensated.\n\n"
      "Example (the paper's reproduction settings):\n"
      "  driftflow filter pipelines/data/mpu6050_static_test.csv --columns gx_lsb,gy_lsb,gz_lsb "
      "\\\n      --output out/mpu6050_comp.csv --report out/report.json --transition paper "
      "--clip-apply stream");
  app.add_option("file", file_, "CSV file with a header line")->required()->type_name("FILE.csv");
  columns_option_ =
      app.add_option("--columns", columns_,
                     "comma-separated columns to filter, by header name; default: every column but "
                     "the time column")
          ->type_name("a,b,c");
  app.add_option("--output", output_,
                 "output CSV: every input row unchanged plus <name>_comp per filtered column")
      ->required()
      ->type_name("OUT.csv");
  app.add_option("--report", report_,
                 "JSON report per column: n_rows, n_prior, raw_std, comp_std, tau, m, l, q, r, "
                 "seconds, and Allan-deviation figures")
      ->type_name("REPORT.json");
  app.add_option("--plot", plot_,
                 "SVG plot: raw and compensated series per column, and their Allan deviations")
      ->type_name("FILE.svg");
  app.add_option("--time", time_,
                 "time column in seconds for the sample period (default: t_s when present; "
                 "'none' for no time column)")
      ->type_name("NAME");
  flags_.add(app, tool_params::rate);
  flags_.add(app, tool_params::max_rows);
  flags_.add(app, tool_params::threads);
  app.add_flag("--quiet", quiet_, "print no table and no progress");
  add_compensator_flags(flags_, app);
}

int FilterCommand::run() {
  const CompensatorOptions options = compensator_options(flags_);
  const int threads = flags_.integer(tool_params::threads);
  const double rate = flags_.number(tool_params::rate);
  const auto max_rows = static_cast<std::size_t>(flags_.number(tool_params::max_rows));
  const std::vector<std::string> columns = split_list(columns_);
  if (columns_option_->count() > 0 && columns.empty()) {
    throw Error("--columns: no column name in '" + columns_ + "'");
  }
  // Every output is checked and opened before any work, so a bad path costs nothing and no
  // output is left behind when the run fails.
  const std::vector<std::pair<const std::string*, const char*>> outputs = {
      {&output_, "--output"}, {&report_, "--report"}, {&plot_, "--plot"}};
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    const auto& [path, flag] = outputs[i];
    if (i > 0 && path->empty()) continue;  // --report and --plot are optional
    check_output_path(*path, flag, file_);
    for (std::size_t j = 0; j < i; ++j) {
      if (*path == *outputs[j].first) {
        throw Error(std::string(flag) + " and " + outputs[j].second + " name the same file");
      }
    }
  }
  std::optional<AtomicFile> out_file, report_file, plot_file;
  make_parent_dirs(output_);
  out_file.emplace(output_);
  if (!report_.empty()) {
    make_parent_dirs(report_);
    report_file.emplace(report_);
  }
  if (!plot_.empty()) {
    make_parent_dirs(plot_);
    plot_file.emplace(plot_);
  }
  std::optional<tbb::global_control> limit;
  if (threads > 0) {
    limit.emplace(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  }

  InputRequest req;
  req.path = file_;
  req.columns = columns;
  req.time_column = time_;
  req.max_rows = max_rows;
  req.keep_lines = true;
  const Input in = read_input(req);
  if (in.columns.empty()) throw Error(file_ + ": there is no column to filter");
  const std::size_t n_rows = in.rows();
  const auto n_prior = static_cast<std::size_t>(options.n_min);
  const auto min_prior = static_cast<std::size_t>(compensator_params::n_min.min);
  if (n_rows <= min_prior) {
    throw Error(file_ + ": " + std::to_string(n_rows) + " data rows; the method needs more than " +
                std::to_string(min_prior) + " (a prior window of at least " +
                std::to_string(min_prior) + " rows, and rows to compensate)");
  }
  if (n_rows <= n_prior) {
    throw Error(file_ + ": " + std::to_string(n_rows) + " data rows, not more than --n-min " +
                std::to_string(options.n_min) +
                ": nothing would be compensated; lower --n-min below " + std::to_string(n_rows));
  }
  for (const std::string& c : in.columns) {
    if (std::find(in.header.begin(), in.header.end(), c + "_comp") != in.header.end()) {
      throw Error(file_ + ":1: the input already has a column '" + c +
                  "_comp', the name of the output column for '" + c + "'");
    }
  }
  std::optional<double> dt = median_step(in.time);
  if (rate > 0) dt = 1.0 / rate;

  // The lanes, in parallel; each lane's samples in order.
  std::vector<Lane> lanes(in.columns.size());
  Progress progress("filter", n_rows * lanes.size(), !quiet_);
  tbb::parallel_for(std::size_t{0}, lanes.size(), [&](std::size_t c) {
    Lane& lane = lanes[c];
    lane.column = in.columns[c];
    const std::vector<double>& x = in.values[c];
    const auto start = std::chrono::steady_clock::now();
    std::uint64_t k = 0;
    try {
      lane.compensator.emplace(options);
      std::optional<Compensator> base;
      if (options.method == Method::akf_psr) {
        CompensatorOptions b = options;
        b.method = Method::ar1_kf;
        base.emplace(b);
        lane.baseline.resize(n_rows);
      }
      lane.comp.resize(n_rows);
      for (; k < n_rows; ++k) {
        lane.comp[k] = lane.compensator->push(x[k]);
        if (base) lane.baseline[k] = base->push(x[k]);
        if ((k & 4095) == 4095) progress.add(4096);
      }
      const Compensator& ar1 = base ? *base : *lane.compensator;
      if (ar1.ar1()) lane.ar1_fit = ar1.ar1()->fit();
    } catch (const Error& e) {
      lane.error = e.what();
      lane.sample = e.sample();
    }
    lane.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  });
  progress.finish();
  for (const Lane& lane : lanes) {  // the first failing lane, in column order
    if (lane.error.empty()) continue;
    if (!lane.sample) {  // about the prior window as a whole: no one cell is at fault
      throw Error(file_ + ": column '" + lane.column + "', prior window (lines " +
                  std::to_string(in.line_numbers.front()) + "-" +
                  std::to_string(in.line_numbers[n_prior - 1]) + "): " + lane.error);
    }
    const std::size_t row = std::min<std::size_t>(*lane.sample, n_rows - 1);
    throw Error(in.where(row, lane.column) + ": column '" + lane.column + "'" +
                (row < n_prior ? " (prior window: the first " + std::to_string(n_prior) + " rows)"
                               : std::string()) +
                ": " + lane.error);
  }

  // The output: every row as read, plus the compensated columns.
  {
    AtomicFile& out = *out_file;
    std::string buf = in.header_text;
    for (const Lane& lane : lanes) buf += "," + csv::quote(lane.column + "_comp");
    buf += "\n";
    for (std::size_t i = 0; i < n_rows; ++i) {
      buf += in.lines[i];
      for (const Lane& lane : lanes) {
        buf += ',';
        csv::append_number(buf, lane.comp[i]);
      }
      buf += '\n';
      if (buf.size() > (1u << 20)) {
        out.write(buf);
        buf.clear();
      }
    }
    out.write(buf);
  }

  std::vector<Figures> figs;
  for (std::size_t c = 0; c < lanes.size(); ++c)
    figs.push_back(figures(lanes[c], in.values[c], n_prior, dt));
  const bool akf = options.method == Method::akf_psr;
  const std::string method_text =
      std::string(choice_name(compensator_params::method, options.method)) +
      (akf ? " (transition " +
                 std::string(choice_name(akf_params::transition, options.transition)) +
                 ", adaptive " + std::string(choice_name(akf_params::adaptive, options.adaptive)) +
                 ", clip " +
                 std::string(choice_name(outlier_clip_params::apply, options.clip_apply)) + ")"
           : std::string());

  if (!report_.empty()) {
    nlohmann::json j = nlohmann::json::object();
    for (std::size_t c = 0; c < lanes.size(); ++c) {
      const Lane& lane = lanes[c];
      const Figures& f = figs[c];
      const Compensator& comp = *lane.compensator;
      nlohmann::json o;
      o["file"] = file_;
      o["method"] = choice_name(compensator_params::method, options.method);
      if (akf) {
        o["transition"] = choice_name(akf_params::transition, options.transition);
        o["adaptive"] = choice_name(akf_params::adaptive, options.adaptive);
        o["clip_apply"] = choice_name(outlier_clip_params::apply, options.clip_apply);
      }
      o["n_rows"] = n_rows;
      o["truncated"] = in.truncated;  // stopped at --max-rows with rows left in the file
      o["n_prior"] = n_prior;
      o["n_evaluated"] = f.n_eval;
      o["n_nonfinite"] = f.n_nonfinite;
      o["raw_std"] = json_number(f.raw_std);
      o["comp_std"] = json_number(f.comp_std);
      o["ratio"] = json_number(f.comp_std / f.raw_std);
      if (akf) o["ar1_std"] = json_number(f.ar1_std);
      if (lane.ar1_fit) {
        o["ar1_phi"] = json_number(lane.ar1_fit->phi);
        o["ar1_w"] = json_number(lane.ar1_fit->w);
      }
      o["tau"] = comp.tau();
      o["m"] = comp.m();
      o["l"] = comp.l();
      o["q"] = json_number(comp.q());
      o["r"] = json_number(comp.r());
      o["q_r_units"] = akf ? "normalised^2" : "input^2";
      if (const CcResult* cc = comp.cc()) {
        o["tau_w"] = cc->tau_w;
        o["m_unclamped"] = cc->m_unclamped;
        o["cc_warnings"] = cc->warnings;
      }
      o["seconds"] = lane.seconds;
      if (f.raw_adev) {
        nlohmann::json a;
        a["dt_s"] = *dt;
        a["tau_s"] = f.raw_adev->tau;
        a["raw_adev"] = f.raw_adev->adev;
        a["comp_adev"] = f.comp_adev->adev;
        a["raw_arw"] = json_number(f.raw_arw);
        a["comp_arw"] = json_number(f.comp_arw);
        a["raw_bias_instability"] = json_number(f.raw_bi);
        a["comp_bias_instability"] = json_number(f.comp_bi);
        a["raw_angle_end"] = json_number(f.raw_angle);
        a["comp_angle_end"] = json_number(f.comp_angle);
        a["units"] =
            "adev and bias instability in input units; arw in input units * s^0.5; angles in "
            "input units * s, bias = prior mean";
        o["allan"] = a;
      } else {
        o["allan"] = nullptr;
      }
      j[lane.column] = o;
    }
    report_file->write(j.dump(2) + "\n");
  }

  if (!plot_.empty()) {
    static const char* colors[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e"};
    std::vector<Panel> panels;
    // The time series of a few seconds after the prior window, where the samples can be told
    // apart; the Allan deviation covers the whole evaluated part.
    const std::size_t zoom = std::min<std::size_t>(
        n_rows - n_prior, dt ? static_cast<std::size_t>(std::llround(5.0 / *dt)) : 500);
    std::vector<double> t(zoom);
    for (std::size_t i = 0; i < zoom; ++i) {
      const std::size_t row = n_prior + i;
      t[i] = in.time.size() == n_rows
                 ? in.time[row]
                 : (dt ? static_cast<double>(row) * *dt : static_cast<double>(row));
    }
    auto window = [&](const std::vector<double>& v) {
      const auto from = v.begin() + static_cast<std::ptrdiff_t>(n_prior);
      return std::vector<double>(from, from + static_cast<std::ptrdiff_t>(zoom));
    };
    Panel allan;
    allan.title = "overlapping Allan deviation after the prior window";
    allan.x_label = "cluster time tau (s)";
    allan.y_label = "Allan deviation (input units)";
    allan.log_x = allan.log_y = true;
    for (std::size_t c = 0; c < lanes.size(); ++c) {
      Panel p;
      p.title = lanes[c].column + ": the first " + std::to_string(zoom) +
                " samples after the prior window (std over all " + std::to_string(figs[c].n_eval) +
                ": " + fmt(figs[c].raw_std) + " -> " + fmt(figs[c].comp_std) + ")";
      p.x_label = dt ? "time (s)" : "row";
      p.y_label = lanes[c].column;
      p.series.push_back({"raw", t, window(in.values[c]), "#aaaaaa"});
      if (!lanes[c].baseline.empty()) {
        p.series.push_back({"AR(1) KF", t, window(lanes[c].baseline), "#ff7f0e", true});
      }
      p.series.push_back({"compensated", t, window(lanes[c].comp), colors[c % 5]});
      panels.push_back(std::move(p));
      if (figs[c].raw_adev) {
        allan.series.push_back({lanes[c].column + " raw", figs[c].raw_adev->tau,
                                figs[c].raw_adev->adev, colors[c % 5], true});
        allan.series.push_back({lanes[c].column + " comp", figs[c].comp_adev->tau,
                                figs[c].comp_adev->adev, colors[c % 5]});
      }
    }
    if (!allan.series.empty()) panels.push_back(std::move(allan));
    plot_file->write(render_svg(file_ + ": " + method_text, panels));
  }

  // All outputs are complete: put them under their names together.
  out_file->commit();
  if (report_file) report_file->commit();
  if (plot_file) plot_file->commit();

  if (!quiet_) {
    std::cout << file_ << ": " << method_text << "; n_min " << options.n_min << ", "
              << n_rows - n_prior << " rows evaluated"
              << (in.truncated ? " (stopped at --max-rows)" : "") << "\n\n";
    std::vector<std::string> head = {"column", "raw std", "comp std", "ratio"};
    if (akf) head.insert(head.end(), {"tau", "m", "l", "AR(1) std", "AR(1) ratio"});
    Table table(head);
    for (std::size_t c = 0; c < lanes.size(); ++c) {
      const Figures& f = figs[c];
      const Compensator& comp = *lanes[c].compensator;
      std::vector<std::string> row = {lanes[c].column, fmt(f.raw_std), fmt(f.comp_std),
                                      fmt(f.comp_std / f.raw_std, 3)};
      if (akf) {
        row.insert(row.end(),
                   {std::to_string(comp.tau()), std::to_string(comp.m()), std::to_string(comp.l()),
                    fmt(f.ar1_std), fmt(f.ar1_std / f.raw_std, 3)});
      }
      table.add(row);
    }
    std::cout << table.str();
    if (dt && figs[0].raw_adev) {
      Table allan({"column", "ARW raw", "ARW comp", "bias inst. raw", "bias inst. comp",
                   "angle raw", "angle comp"});
      for (std::size_t c = 0; c < lanes.size(); ++c) {
        const Figures& f = figs[c];
        allan.add({lanes[c].column, fmt(f.raw_arw), fmt(f.comp_arw), fmt(f.raw_bi), fmt(f.comp_bi),
                   fmt(f.raw_angle), fmt(f.comp_angle)});
      }
      std::cout << "\nAllan deviation (sample period " << fmt(*dt) << " s; ARW in input units "
                << "* s^0.5, bias instability in input units) and the angle integrated after "
                << "the prior window, bias = prior mean (input units * s)\n"
                << allan.str();
    }
    std::size_t nonfinite = 0;
    for (const Figures& f : figs) nonfinite += f.n_nonfinite;
    if (nonfinite > 0) {
      std::cout << "\n"
                << nonfinite
                << " non-finite samples after the prior window were passed through as nan "
                   "(the filter advanced on its prediction); the figures leave them out\n";
    }
    std::cout << "\nwrote " << output_ << (report_.empty() ? "" : ", " + report_)
              << (plot_.empty() ? "" : ", " + plot_) << "\n";
  }
  return 0;
}

}  // namespace driftflow::cli
