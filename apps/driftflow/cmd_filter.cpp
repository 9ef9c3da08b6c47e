// driftflow filter: a one-file pipeline built from flags. Each named column is one lane,
// compensated on its own; the lanes run in parallel in the same flow graph as `driftflow run`.
// The output holds every input row unchanged plus one <name>_comp column per lane.
#include <iostream>
#include <sstream>

#include <driftflow/compensator.hpp>
#include <driftflow/error.hpp>
#include <driftflow/pipeline.hpp>
#include <driftflow/registry.hpp>

#include "app_util.hpp"
#include "commands.hpp"
#include "compensator_flags.hpp"
#include "engine/output_file.hpp"
#include "report/report_params.hpp"
#include "run_progress.hpp"
#include "sink_csv/csv_sink.hpp"
#include "source_file/file_source.hpp"
#include "stop_signals.hpp"

namespace driftflow::cli {

namespace {

StageConfig config(StageKind kind, const char* type) {
  StageConfig c;
  c.type = builtin_stages().find(kind, type);
  c.values = ParamValues(c.type->params);
  return c;
}

}  // namespace

void FilterCommand::setup(CLI::App& app) {
  app.description(
      "Compensate the random drift of gyro columns, each column one lane filtered on its own, "
      "with AKF-PSR (or its AR(1) Kalman baseline). The first n-min rows of each lane are its "
      "prior window: they are copied unchanged and fit the model (clip, normalisation, C-C "
      "estimate of tau and m, noise levels); every later row is compensated. This is a "
      "one-file pipeline: `driftflow run` takes the same stages from YAML.\n\n"
      "Example (the paper's reproduction settings):\n"
      "  driftflow filter pipelines/data/mpu6050_static_test.csv --columns gx_lsb,gy_lsb,gz_lsb "
      "\\\n      --output out/mpu6050_comp.csv --report out/report.json --transition paper "
      "--adaptive none --clip-apply stream\n\n"
      "The default (--adaptive rest_level) outputs the rest level at rest, the in-run bias "
      "tracked, and every rotation it detects with that drift removed (--min-rate: the slowest "
      "persistent rate that counts as rotation); --adaptive motion runs the paper's filter at "
      "rest and lets fast motion through; --adaptive none with --clip-apply stream is the "
      "paper's experiment on a static gyro.");
  app.add_option("file", file_, "CSV file with a header line")->required()->type_name("FILE.csv");
  columns_option_ = app.add_option("--columns", columns_,
                                   "comma-separated columns to filter, by header name; default: "
                                   "every column but the time column")
                        ->type_name("a,b,c");
  app.add_option("--output", output_,
                 "output CSV: every input row unchanged plus <name>_comp per filtered column")
      ->required()
      ->type_name("OUT.csv");
  app.add_option("--report", report_,
                 "JSON report per column: n_rows, n_prior, raw_std, comp_std, tau, m, l, q, r, "
                 "seconds, bad rows, and Allan-deviation figures")
      ->type_name("REPORT.json");
  app.add_option("--plot", plot_,
                 "SVG plot per column: the whole run, a close-up after the prior window, and "
                 "the Allan deviation before and after")
      ->type_name("FILE.svg");
  app.add_option("--time", time_,
                 "time column in seconds for the sample period (default: t_s when present; "
                 "'none' for no time column)")
      ->type_name("NAME");
  app.add_option("--delimiter", delimiter_,
                 std::string(file_params::delimiter.doc) + "; default ','")
      ->type_name("CHAR");
  flags_.add(app, tool_params::rate);
  flags_.add(app, tool_params::max_rows);
  flags_.add(app, file_params::bad_rows);
  add_model_flags(app, save_model_, load_model_);
  flags_.add(app, tool_params::threads);
  app.add_flag("--quiet", quiet_, "print no table and no progress");
  add_compensator_flags(flags_, app);
}

int FilterCommand::run() {
  const CompensatorOptions options = compensator_options(flags_);
  const int threads = flags_.integer(tool_params::threads);
  const double rate = flags_.number(tool_params::rate);
  const double max_rows = flags_.number(tool_params::max_rows);
  const std::vector<std::string> columns = split_list(columns_);
  if (columns_option_->count() > 0 && columns.empty()) {
    throw Error("--columns: no column name in '" + columns_ + "'");
  }
  // Every output path is checked before any work; the sinks open them before the first row.
  const std::vector<std::pair<const std::string*, const char*>> outputs = {
      {&output_, "--output"}, {&report_, "--report"}, {&plot_, "--plot"}};
  if (output_.empty()) check_output_path(output_, "--output", file_);  // required: says so
  check_output_paths(outputs, file_);

  PipelineSpec spec;
  spec.name = "filter";
  spec.n_min = static_cast<std::uint64_t>(options.n_min);
  StageConfig source = config(StageKind::source, "file");
  source.values.set(file_params::path, file_);
  if (!columns.empty()) source.values.set(file_params::columns, columns);
  if (!time_.empty()) source.values.set(file_params::time, time_);
  if (!delimiter_.empty()) source.values.set(file_params::delimiter, delimiter_);
  source.values.set(file_params::max_rows, max_rows);
  source.values.set(file_params::rate, rate);
  source.values.set(file_params::bad_rows, flags_.choice(file_params::bad_rows));
  spec.sources.push_back(std::move(source));
  spec.stages = compensator_stages(options);
  StageConfig csv = config(StageKind::sink, "csv");
  csv.values.set(csv_params::path, output_);
  spec.sinks.push_back(std::move(csv));
  spec.sinks.push_back(filter_report(options.method, report_, plot_));
  spec.model_save = save_model_;
  spec.model_load = load_model_;

  install_stop_handlers();
  RunOptions run;
  run.threads = threads;
  run.stop = &stop_flag();
  if (!quiet_) run.progress_callback = progress_printer("filter");
  const RunSummary r = run_pipeline(spec, run);
  if (run.progress_callback) std::fprintf(stderr, "\r\033[K");

  const std::uint64_t rows = r.rows_written.empty() ? 0 : r.rows_written[0];
  const auto min_prior = static_cast<std::uint64_t>(compensator_params::n_min.min);
  if (r.status == RunSummary::Status::failed && r.prior_incomplete) {
    // Nothing was compensated, and the run committed nothing: say why in the flags' terms.
    const std::uint64_t read = r.rows_read.empty() ? 0 : r.rows_read[0];
    if (read <= min_prior) {
      throw Error(file_ + ": " + std::to_string(read) + " data rows; the method needs more than " +
                  std::to_string(min_prior) + " (a prior window of at least " +
                  std::to_string(min_prior) + " rows, and rows to compensate)");
    }
    throw Error(file_ + ": " + std::to_string(read) + " data rows, not more than --n-min " +
                std::to_string(options.n_min) +
                ": nothing would be compensated; lower --n-min below " + std::to_string(read));
  }
  if (r.status == RunSummary::Status::failed) {
    std::cerr << "driftflow: error: " << r.error << unwritten_rows(r) << "\n";
    return r.input_error ? 2 : 1;
  }
  // With an output on standard output (-, /dev/stdout), the table goes to stderr.
  bool on_stdout = false;
  for (const auto& [path, flag] : outputs) {
    on_stdout =
        on_stdout || (!path->empty() && output_identity(*path) == output_identity("/dev/stdout"));
  }
  std::ostream& out = on_stdout ? std::cerr : std::cout;
  if (!quiet_) {
    print_lane_warnings(r);
    out << file_ << ": " << describe_method(options) << "; n_min " << options.n_min << ", "
        << (!load_model_.empty()
                ? std::to_string(rows) + " rows evaluated (the model of " + load_model_ + ")"
            : rows > spec.n_min ? std::to_string(rows - spec.n_min) + " rows evaluated"
                                : "the prior window did not complete")
        << (!r.faults.empty() && r.faults[0].truncated ? " (stopped at --max-rows)" : "") << "\n\n";
    for (const std::string& t : r.texts) out << t;
    out << "\n";
    for (const std::string& o : r.outputs) out << "wrote " << o << "\n";
  }
  if (r.status == RunSummary::Status::interrupted) {
    std::cerr << "driftflow: " << stopped_message(r) << "\n";
    return stop_status();
  }
  return 0;
}

}  // namespace driftflow::cli
