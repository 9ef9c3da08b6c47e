// driftflow allan: the noise of a recording, column by column: the exact overlapping Allan,
// modified Allan and Hadamard deviations with confidence intervals, and the noise terms read
// from them, in one streaming pass over the file (docs/ALLAN.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <driftflow/allan.hpp>
#include <driftflow/error.hpp>
#include <driftflow/pipeline.hpp>
#include <driftflow/registry.hpp>

#include "analysis/allan_output.hpp"
#include "analysis/svg_plot.hpp"
#include "app_util.hpp"
#include "commands.hpp"
#include "engine/output_file.hpp"
#include "source_file/csv.hpp"
#include "source_file/file_source.hpp"

namespace driftflow::cli {

void AllanCommand::setup(CLI::App& app) {
  app.description(
      "The noise of a recording at rest, column by column, before anyone compensates it: the "
      "exact overlapping Allan deviation (IEEE Std 952) with its confidence interval, the "
      "modified Allan and overlapping Hadamard deviations, and the noise terms read from the "
      "slopes: quantisation Q (-1), angle random walk N (-1/2, at 1 s), bias instability B (the "
      "flat part), rate random walk K (+1/2, at 3 s) and rate ramp R (+1), each with the range "
      "of cluster times it was read from, or marked as an upper bound where the curve has no "
      "part of that slope. In deg/sqrt(h), deg/h and deg/h/sqrt(h) when the rates are in deg/s "
      "or rad/s. One pass over the file, memory bounded by the largest cluster time "
      "(docs/ALLAN.md).\n\nExamples:\n"
      "  driftflow allan pipelines/data/mpu6050_static_test.csv --columns gx_lsb,gy_lsb,gz_lsb "
      "--scale 131 --plot out/allan.svg\n"
      "  driftflow allan pipelines/data/mpu6050_static_test.csv --scale 131 --json "
      "out/allan.json --kalibr out/imu.yaml --rostopic /mpu/imu");
  app.add_option("file", file_, "CSV file with a header line")->required()->type_name("FILE.csv");
  app.add_option("--columns", columns_,
                 "the gyro columns, by header name; default: every column but the time column "
                 "and the --accel ones")
      ->type_name("a,b,c");
  app.add_option("--accel", accel_,
                 "accelerometer columns (m/s^2) for the Kalibr file's accelerometer fields")
      ->type_name("a,b,c");
  app.add_option("--scale", scale_,
                 "gyro input units per deg/s (131 for MPU-6050 counts); the rates are then in "
                 "deg/s. Default 1")
      ->type_name("X");
  app.add_option("--unit", unit_,
                 "the gyro rates' unit: deg/s or rad/s (default: from the column name, _dps or "
                 "_rads, or deg/s with --scale); another name is kept as it is, without "
                 "conversion")
      ->type_name("UNIT");
  app.add_option("--time", time_,
                 "time column in seconds for the sample rate (default: t_s when present; "
                 "'none' for no time column)")
      ->type_name("NAME");
  app.add_option("--rate", rate_, "sample rate in Hz (default: from the time column)")
      ->type_name("HZ");
  app.add_option("--taus", taus_,
                 "cluster times: octave (powers of two of the sample period), decade (10 a "
                 "decade), decade:N or all (every multiple; slow on long files). Default octave")
      ->type_name("SPACING");
  app.add_option("--min-clusters", min_clusters_,
                 "the largest cluster time has at least this many non-overlapping clusters. "
                 "Default 9")
      ->type_name("N");
  app.add_option("--max-tau", max_tau_, "the largest cluster time, in s (default: none)")
      ->type_name("SECONDS");
  app.add_option("--json", json_, "every curve and term as JSON, one object per column")
      ->type_name("OUT.json");
  app.add_option("--plot", plot_,
                 "SVG: each column's Allan deviation with its confidence band, the slope lines "
                 "and the read-off points")
      ->type_name("OUT.svg");
  app.add_option("--kalibr", kalibr_,
                 "a Kalibr / OpenVINS IMU noise model (the mean of the gyro columns)")
      ->type_name("imu.yaml");
  app.add_option("--rostopic", rostopic_, "the IMU topic in the Kalibr file; default /imu0")
      ->type_name("TOPIC");
  app.add_flag("--quiet", quiet_, "print no table and no progress");
}

int AllanCommand::run() {
  if (!(scale_ > 0) || !std::isfinite(scale_)) throw Error("--scale must be a positive number");
  if (rate_ && !(*rate_ > 0)) throw Error("--rate must be a positive number of Hz");
  int per_decade = 10;
  AllanOptions base;
  base.spacing = allan_output::tau_spacing(taus_, per_decade, "--taus");
  base.per_decade = per_decade;
  base.min_clusters = min_clusters_;
  if (!(min_clusters_ >= 2)) throw Error("--min-clusters must be at least 2");
  // Given, it must be a bound: 0, nan and inf were once taken for none, in silence.
  if (max_tau_ && !(*max_tau_ > 0 && std::isfinite(*max_tau_)))
    throw Error("--max-tau must be a positive number of seconds");
  base.max_tau_s = max_tau_.value_or(0);
  const std::pair<const std::string*, const char*> outputs[] = {
      {&json_, "--json"}, {&plot_, "--plot"}, {&kalibr_, "--kalibr"}};
  check_output_paths(outputs, file_);
  const std::vector<std::string> accel = split_list(accel_);
  std::vector<std::string> gyro = split_list(columns_);

  // The file source reads the rows: a bad cell is an error naming file, line and column.
  StageConfig src;
  src.type = builtin_stages().find(StageKind::source, "file");
  src.values = ParamValues(src.type->params);
  src.values.set(file_params::path, file_);
  if (!time_.empty()) src.values.set(file_params::time, time_);
  src.values.set(file_params::bad_rows,
                 static_cast<double>(choice_index(file_params::bad_rows, "fail")));
  if (!gyro.empty()) {
    std::vector<std::string> all = gyro;
    all.insert(all.end(), accel.begin(), accel.end());
    src.values.set(file_params::columns, all);
  }
  SourceContext ctx;
  ctx.chunk_rows = 16384;
  ctx.chunk_samples = 65536;
  ctx.bad_row_note = " (the Allan analysis needs every row: a gap would join two stretches)";
  const std::unique_ptr<Source> source = src.type->make_source(src.values, ctx);
  const std::vector<std::string> names = source->columns();
  if (gyro.empty()) {
    for (const std::string& c : names)
      if (std::find(accel.begin(), accel.end(), c) == accel.end()) gyro.push_back(c);
    if (gyro.empty()) throw Error(file_ + ": no gyro column (every column is in --accel)");
  }
  // A pipe can be read once: its length cannot be counted first, so --max-tau sizes the buffer.
  if (std::filesystem::is_regular_file(file_)) {
    base.expected_samples = csv::count_lines(file_);
  } else if (!max_tau_) {
    throw Error(file_ +
                " is not a regular file, so its rows cannot be counted before the pass: "
                "give --max-tau");
  }

  std::vector<bool> is_gyro(names.size());
  for (std::size_t k = 0; k < names.size(); ++k)
    is_gyro[k] = std::find(gyro.begin(), gyro.end(), names[k]) != gyro.end();
  std::vector<allan_output::Column> columns(names.size());
  std::vector<std::optional<AllanAnalysis>> analyses(names.size());
  std::vector<double> values;
  Progress progress("allan", base.expected_samples, !quiet_ && is_terminal(stderr));
  std::uint64_t rows = 0;
  for (Chunk c; source->next(c); c = Chunk{}) {
    if (!analyses[0]) {
      base.rate_hz = rate_ ? *rate_ : std::isfinite(c.period) && c.period > 0 ? 1 / c.period : 0;
      if (!(base.rate_hz > 0)) throw Error(no_rate(file_, source->faults()) + "; give --rate");
      for (std::size_t k = 0; k < names.size(); ++k) {
        columns[k].name = names[k];
        columns[k].unit =
            is_gyro[k] ? allan_output::unit_of(unit_, names[k], scale_ != 1, columns[k].unit_text)
                       : RateUnit::other;
        if (!is_gyro[k]) columns[k].unit_text = "m/s^2";
        analyses[k].emplace(base);
      }
    }
    for (std::size_t k = 0; k < names.size(); ++k) {
      values.clear();
      for (const Sample& s : c.lanes[k]) values.push_back(is_gyro[k] ? s.value / scale_ : s.value);
      try {
        analyses[k]->add(values);
      } catch (const Error& e) {
        // "allan: rate 699 is ...": said as the file's row, the rate after --scale.
        const std::string what = e.what();
        const std::size_t is = what.find(" is ");
        if (!e.sample() || is == std::string::npos) throw;
        throw Error(file_ + ": column '" + names[k] + "': data row " +
                    std::to_string(*e.sample() + 1) + what.substr(is) +
                    (is_gyro[k] && scale_ != 1 ? " (after --scale)" : ""));
      }
    }
    rows += c.rows();
    progress.add(c.rows());
  }
  progress.finish();
  if (!analyses[0]) throw Error(file_ + ": no data row");
  // The deviations take the rows as evenly spaced: a gap or a stamp out of order is the user's
  // to know of, though the rate is known.
  if (const std::string t = time_faults(source->faults()); !t.empty() && !quiet_) {
    std::fprintf(stderr,
                 "driftflow: warning: %s: time stamps: %s; the analysis takes the rows as evenly "
                 "spaced at %s Hz\n",
                 file_.c_str(), t.c_str(), fmt(base.rate_hz, 6).c_str());
  }
  for (std::size_t k = 0; k < names.size(); ++k) columns[k].result = analyses[k]->result();
  if (columns[0].result.tau_s.empty()) {
    throw Error(file_ + ": " + std::to_string(rows) + " rows are too few for " +
                fmt(min_clusters_, 6) + " clusters of one sample (--min-clusters)");
  }
  std::vector<allan_output::Column> gyro_cols, accel_cols;
  for (allan_output::Column& c : columns)
    (std::find(gyro.begin(), gyro.end(), c.name) != gyro.end() ? gyro_cols : accel_cols)
        .push_back(c);

  if (!json_.empty()) {
    nlohmann::json j = nlohmann::json::object();
    for (const allan_output::Column& c : columns) j[c.name] = allan_output::to_json(c);
    make_parent_dirs(json_);
    AtomicFile f(json_);
    f.write(j.dump(1) + "\n");
    f.commit();
  }
  if (!kalibr_.empty()) {
    const std::string text =
        allan_output::kalibr_yaml(gyro_cols, accel_cols, rostopic_, base.rate_hz, file_);
    make_parent_dirs(kalibr_);
    AtomicFile f(kalibr_);
    f.write(text);
    f.commit();
  }
  if (!plot_.empty()) {
    std::vector<plot::Panel> panels;
    for (const allan_output::Column& c : columns) {
      panels.push_back(
          allan_output::allan_panel(c.name, {{c.name, &c.result, "#1f77b4"}}, c.unit, c.unit_text));
    }
    make_parent_dirs(plot_);
    AtomicFile f(plot_);
    f.write(plot::render_svg("driftflow allan: " + file_, panels, 1, 960, 420));
    f.commit();
  }
  if (!quiet_) {
    const AllanResult& r = columns[0].result;
    std::cout << std::filesystem::path(file_).filename().string() << ": " << columns.size()
              << " column" << (columns.size() > 1 ? "s" : "") << ", " << r.n << " rows at "
              << fmt(r.rate_hz, 6) << " Hz (" << fmt(r.n / r.rate_hz, 4) << " s), gyro rates in "
              << gyro_cols[0].unit_text << "\n"
              << allan_output::noise_table(gyro_cols);
    if (!accel_cols.empty()) std::cout << allan_output::noise_table(accel_cols);
    std::cout << "Read from the overlapping Allan deviation at " << r.tau_s.size()
              << " cluster times, " << fmt(r.tau_s.front(), 3) << " s to " << fmt(r.tau_s.back(), 4)
              << " s (at least " << fmt(min_clusters_, 3)
              << " non-overlapping clusters each); '<=': an upper bound, no part of the curve "
                 "has that slope.\n";
  }
  return 0;
}

}  // namespace driftflow::cli
