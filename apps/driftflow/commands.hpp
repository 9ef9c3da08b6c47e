// The subcommands of the driftflow tool. Each registers its flags on a CLI11 subcommand and
// runs after parsing; run() returns the exit status and throws driftflow::Error for bad input
// (status 2) or std::runtime_error for a failure of the environment (status 1).
//
// Threading: the main thread calls setup() and run(). Lifetime: a command must outlive the
// CLI::App it was set up on.
#pragma once

#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <driftflow/compensator.hpp>
#include <driftflow/pipeline.hpp>

#include "cli_params.hpp"

namespace driftflow::cli {

class AllanCommand {
 public:
  void setup(CLI::App& app);
  int run();

 private:
  std::string file_, columns_, accel_, unit_, time_, json_, plot_, kalibr_;
  std::string taus_ = "octave", rostopic_ = "/imu0";
  double scale_ = 1, min_clusters_ = 9;
  std::optional<double> max_tau_;  // --max-tau, when given
  std::optional<double> rate_;
  bool quiet_ = false;
};

class EstimateCommand {
 public:
  void setup(CLI::App& app);
  int run();

 private:
  ParamFlags flags_;
  std::string file_, column_, plot_;
  bool json_ = false;
};

// --save-model DIR and --load-model DIR (engine/saved_model.hpp), for filter and run.
void add_model_flags(CLI::App& app, std::string& save, std::string& load);

class FilterCommand {
 public:
  void setup(CLI::App& app);
  int run();

 private:
  ParamFlags flags_;
  std::string file_, columns_, output_, report_, plot_, time_, delimiter_;
  std::string save_model_, load_model_;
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
  std::string file_, out_dir_, save_model_, load_model_;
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
  bool json_ = false;
  std::vector<std::string> plugins_;
};

}  // namespace driftflow::cli
