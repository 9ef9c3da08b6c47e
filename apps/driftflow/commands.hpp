// The subcommands of the driftflow tool. Each registers its flags on a CLI11 subcommand and
// runs after parsing; run() returns the exit status and throws driftflow::Error for bad input
// (status 2) or std::runtime_error for a failure of the environment (status 1).
//
// Threading: the main thread calls setup() and run(). Lifetime: a command must outlive the
// CLI::App it was set up on.
#pragma once

#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include <driftflow/compensator.hpp>
#include <driftflow/pipeline.hpp>

#include "cli_params.hpp"

namespace driftflow::cli {

// The compensator's flags, each from its parameter declaration, and the options they give
// (checked, with the flags' names in the messages). Shared by filter and motion.
void add_compensator_flags(ParamFlags& f, CLI::App& app);
CompensatorOptions compensator_options(const ParamFlags& f);

class EstimateCommand {
 public:
  void setup(CLI::App& app);
  int run();

 private:
  ParamFlags flags_;
  std::string file_, column_, plot_;
  bool json_ = false;
};

class FilterCommand {
 public:
  void setup(CLI::App& app);
  int run();

 private:
  ParamFlags flags_;
  std::string file_, columns_, output_, report_, plot_, time_, delimiter_;
  CLI::Option* columns_option_ = nullptr;
  bool quiet_ = false;
};

class MotionCommand {
 public:
  void setup(CLI::App& app);
  int run();

 private:
  ParamFlags flags_;
  std::string file_, column_, json_, plot_, markdown_;
  double scale_ = 1, start_ = 0;
  bool moving_ = false;
  std::string scenarios_ = "all";  // motion, retention, mixed or all
  std::vector<double> sweep_;      // --sweep-min-rate: min_rate as multiples of the prior's std
};

class RunCommand {
 public:
  void setup(CLI::App& app);
  int run();

 private:
  ParamFlags flags_;
  std::string file_, out_dir_;
  std::vector<std::string> sets_;
  bool quiet_ = false;
};

class StagesCommand {
 public:
  void setup(CLI::App& app);
  int run();

 private:
  std::string name_;
  bool markdown_ = false;
  std::vector<std::string> plugins_;
};

// Ctrl-C and SIGTERM: the first asks a running pipeline to stop cleanly (it finishes what is in
// flight and writes it), a second one ends the program at once.
std::atomic<bool>& stop_flag();
void install_stop_handlers();
// The exit status for a run that ended by a signal: 128 + its number.
int stop_status();
// For a run that stopped or failed before it wrote every row it read: " (N of the M rows read
// are not in the output: ...)"; "" when every row read was written.
std::string unwritten_rows(const RunSummary& r);

// Renders a run's progress on stderr when it is a terminal.
std::function<void(const RunProgress&)> progress_printer(const std::string& label);

}  // namespace driftflow::cli
