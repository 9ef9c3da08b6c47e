// driftflow: the command-line tool.
#include <cstdio>
#include <exception>
#include <iostream>

#include <driftflow/error.hpp>
#include <driftflow/neighbour_model.hpp>
#include <driftflow/version.hpp>

#include "commands.hpp"
#include "stop_signals.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "driftflow " DRIFTFLOW_VERSION_STRING
      ": compensates the random drift of MEMS gyroscopes sample by sample with AKF-PSR "
      "(Xiao et al., IEEE Sensors Journal 19(14), 2019), or with the paper's AR(1) Kalman "
      "baseline.\n\nStart with:\n"
      "  driftflow filter FILE.csv --columns gx,gy,gz --output OUT.csv   compensate columns\n"
      "  driftflow run PIPELINE.yaml                   many lanes and devices from YAML\n"
      "  driftflow stages [NAME]                       the stages a pipeline can use\n"
      "  driftflow estimate FILE.csv --column gx       the C-C estimate of tau and m\n"
      "  driftflow motion FILE.csv --column gx         turns on real noise: does motion pass?\n"
      "  driftflow allan FILE.csv --columns gx,gy,gz   the noise: Allan deviation, N, B, K\n"
      "and `driftflow COMMAND --help` for each command's options.",
      "driftflow"};
  app.set_version_flag("--version", DRIFTFLOW_VERSION_STRING);
  app.require_subcommand(1);
  driftflow::cli::EstimateCommand estimate;
  driftflow::cli::FilterCommand filter;
  driftflow::cli::RunCommand run;
  driftflow::cli::StagesCommand stages;
  driftflow::cli::MotionCommand motion;
  driftflow::cli::AllanCommand allan;
  CLI::App* fil = app.add_subcommand("filter", "compensate gyro columns of a CSV file");
  CLI::App* rn = app.add_subcommand("run", "run a YAML pipeline: many lanes and devices at once");
  CLI::App* est = app.add_subcommand("estimate", "C-C estimate of the lag tau and dimension m");
  CLI::App* stg = app.add_subcommand("stages", "the stage types a pipeline can use");
  CLI::App* mot = app.add_subcommand(
      "motion",
      "how the filter handles motion: known turns on real resting noise, or a real "
      "moving recording");
  CLI::App* aln = app.add_subcommand(
      "allan", "the noise of a recording: Allan deviations, N, B, K, a Kalibr imu.yaml");
  filter.setup(*fil);
  run.setup(*rn);
  estimate.setup(*est);
  stages.setup(*stg);
  motion.setup(*mot);
  allan.setup(*aln);
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {
    return app.exit(e);  // --help, --version
  } catch (const CLI::ParseError& e) {
    // One line, as for every other bad argument.
    std::cerr << "driftflow: error: " << e.what() << " (see driftflow --help)\n";
    return 2;
  }
  try {
    // A bad DRIFTFLOW_SIMD is said before any input is read, not by the first lane to search.
    driftflow::scan_kernel();
    if (est->parsed()) return estimate.run();
    if (rn->parsed()) return run.run();
    if (stg->parsed()) return stages.run();
    if (mot->parsed()) return motion.run();
    if (aln->parsed()) return allan.run();
    return filter.run();
  } catch (const driftflow::Interrupted&) {
    // Stopped before any row was read (waiting for a FIFO's writer or a header): nothing to
    // write, nothing lost.
    std::cerr << "driftflow: stopped by a signal before any row was read; nothing was written\n";
    return driftflow::cli::stop_status();
  } catch (const driftflow::Error& e) {
    std::cerr << "driftflow: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "driftflow: error: " << e.what() << "\n";
    return 1;
  }
}
