// driftflow run: a YAML pipeline, validated, then run as one flow graph.
#include <algorithm>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <signal.h>
#include <string_view>
#include <thread>

#include <driftflow/error.hpp>
#include <driftflow/pipeline.hpp>
#include <driftflow/registry.hpp>

#include "app_util.hpp"
#include "commands.hpp"
#include "run_progress.hpp"
#include "stop_signals.hpp"

namespace driftflow::cli {

namespace {

// Whether a stage of `spec` filters its lanes: one that is not a built-in preparation. A
// plugin's stage may filter, so it counts. Without one, every output column is its input.
bool filters(const PipelineSpec& spec) {
  static constexpr std::string_view preparations[] = {"outlier_clip", "normalise", "cc_estimate",
                                                      "neighbours"};
  return std::any_of(spec.stages.begin(), spec.stages.end(), [](const StageConfig& c) {
    return c.type->origin != "built-in" ||
           std::find(std::begin(preparations), std::end(preparations), c.type->name) ==
               std::end(preparations);
  });
}

}  // namespace

void RunCommand::setup(CLI::App& app) {
  app.description(
      "Run a YAML pipeline: sources that make lanes (one per column of a file, or per field of "
      "a serial device), the stages every lane runs in order, and the sinks that write the "
      "results. The pipeline is checked completely before anything runs; relative paths "
      "resolve against the YAML file's folder (outputs against --out when given). Ctrl-C stops "
      "cleanly: what was computed is written.\n\nExamples:\n"
      "  driftflow run pipelines/mpu6050_paper.yaml\n"
      "  driftflow run pipelines/multi_device.yaml --threads 2 --set prior=2000 --out /tmp/out\n"
      "  driftflow run pipelines/mpu6050_paper.yaml --save-model /tmp/models\n"
      "  driftflow stages            (the stage types and their parameters)");
  app.add_option("pipeline", file_, "the pipeline's YAML file")
      ->required()
      ->type_name("PIPELINE.yaml");
  app.add_option("--set", sets_,
                 "change a value of the YAML before it is checked, by its path: prior=2000, "
                 "stages[2].t_max=100, sources[0].path=other.csv (repeatable)")
      ->type_name("KEY.PATH=VALUE");
  app.add_option("--out", out_dir_,
                 "resolve relative output paths here instead of the YAML's folder")
      ->type_name("DIR");
  add_model_flags(app, save_model_, load_model_);
  flags_.add(app, tool_params::threads);
  app.add_flag("--quiet", quiet_, "print no summary and no progress");
}

void add_model_flags(CLI::App& app, std::string& save, std::string& load) {
  app.add_option("--save-model", save,
                 "write each lane's fitted model to DIR/<lane>.model.json once its prior "
                 "window completes (docs/MODELS.md)")
      ->type_name("DIR");
  app.add_option("--load-model", load,
                 "start each lane from its model saved in DIR: compensated from the first "
                 "sample, as if its saved prior window had come first")
      ->type_name("DIR");
}

int RunCommand::run() {
  const int threads = flags_.integer(tool_params::threads);
  PipelineSpec spec;
  try {
    spec = load_pipeline(file_, builtin_stages(), sets_, out_dir_);
    if (!save_model_.empty()) spec.model_save = save_model_;
    if (!load_model_.empty()) spec.model_load = load_model_;
  } catch (const PipelineError& e) {
    for (const std::string& p : e.problems()) std::cerr << "driftflow: error: " << p << "\n";
    return 2;
  }
  // Valid (a pipeline of sources and sinks reads, reports and converts), but a user who meant
  // to compensate should hear that nothing will be.
  if (!filters(spec)) {
    std::cerr << "driftflow: warning: " << file_ << ": "
              << (spec.stages.empty() ? "no lane stages" : "no stage filters the lanes")
              << ": each output column is its input; end the stages with akf (after "
                 "outlier_clip, normalise, cc_estimate and neighbours) or ar1_kf to compensate\n";
  }
  install_stop_handlers();
  RunOptions options;
  options.threads = threads;
  options.stop = &stop_flag();
  if (!quiet_) options.progress_callback = progress_printer("run " + spec.name);
  const RunSummary r = run_pipeline(spec, options);
  if (options.progress_callback) std::fprintf(stderr, "\r\033[K");
  if (!quiet_) {
    for (const std::string& t : r.texts) std::cout << t << "\n";
    std::uint64_t rows = 0;
    for (std::uint64_t n : r.rows_written) rows += n;
    std::cout << spec.name << ": " << rows << " rows from " << r.rows_written.size()
              << (r.rows_written.size() == 1 ? " source" : " sources") << ", " << r.models.size()
              << " lanes, in " << fmt(r.seconds, 3) << " s\n";
    for (const std::string& o : r.outputs) std::cout << "wrote " << o << "\n";
  }
  if (!quiet_) print_lane_warnings(r);
  // Lanes that output nothing after their prior window (never completed it, or their input
  // ended with it) compensated nothing (a run in which no lane did is a failure of its own).
  for (std::size_t L = 0; L < r.models.size(); ++L) {
    if (r.status != RunSummary::Status::complete || (L < r.compensated.size() && r.compensated[L]))
      continue;
    std::cerr << "driftflow: warning: lane " << r.lanes[L]
              << (r.models[L] ? " ended with its prior window (prior: "
                              : " never completed its prior window (prior: ")
              << spec.n_min << " samples): it was not compensated\n";
  }
  switch (r.status) {
    case RunSummary::Status::complete:
      return 0;
    case RunSummary::Status::interrupted:
      std::cerr << "driftflow: " << stopped_message(r) << "\n";
      return stop_status();
    case RunSummary::Status::failed:
      std::cerr << "driftflow: error: " << r.error << unwritten_rows(r) << "\n";
      return r.input_error ? 2 : 1;
  }
  return 1;
}

}  // namespace driftflow::cli
