// The subcommands of the driftflow tool. Each registers its flags on a CLI11 subcommand and
// runs after parsing; run() returns the exit status and throws driftflow::Error for bad input
// (status 2) or std::runtime_error for a failure of the environment (status 1).
//
// Threading: the main thread calls setup() and run(). Lifetime: a command must outlive the
// CLI::App it was set up on.
#pragma once

#include <string>

#include "cli_params.hpp"

namespace driftflow::cli {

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
  std::string file_, columns_, output_, report_, plot_, time_;
  CLI::Option* columns_option_ = nullptr;
  bool quiet_ = false;
};

}  // namespace driftflow::cli
