// Command-line flags generated from parameter declarations: the flag name, its help text,
// default and accepted range all come from the ParamSpec, and values are checked against it.
//
// Threading: used by the main thread while parsing. Lifetime: must outlive the CLI::App it
// registers flags on (CLI11 keeps pointers to the stored values).
#pragma once

#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include <driftflow/params.hpp>
#include <driftflow/pipeline.hpp>

#include "source_file/file_source.hpp"

namespace driftflow::cli {

class ParamFlags {
 public:
  // Registers --FLAG for `spec`; FLAG is the parameter name with '-' for '_' unless given.
  void add(CLI::App& app, const ParamSpec& spec, std::string flag = {});
  template <std::size_t N>
  void add_all(CLI::App& app, const ParamSpec* const (&specs)[N]) {
    for (const ParamSpec* s : specs) add(app, *s);
  }

  bool given(const ParamSpec& spec) const;
  // "--name" as registered.
  const std::string& flag(const ParamSpec& spec) const { return find(spec).flag; }
  // The flag of the parameter named `name` ("n_max" -> "--n-max"); "" when none has that name.
  std::string flag_named(std::string_view name) const;
  // The given value or the default, checked against the declaration. Throws driftflow::Error
  // naming the flag. "auto" stands for the special value where the parameter has one.
  double number(const ParamSpec& spec) const;
  int integer(const ParamSpec& spec) const { return static_cast<int>(number(spec)); }
  int choice(const ParamSpec& spec) const;
  template <class Enum>
  Enum choice_as(const ParamSpec& spec) const {
    return static_cast<Enum>(choice(spec));
  }
  // A text parameter: the given value or the default.
  std::string text(const ParamSpec& spec) const;
  // --adaptive: the rule's name, checked against the known rules (Error naming the flag).
  std::string rule(const ParamSpec& spec) const;

 private:
  struct Entry {
    const ParamSpec* spec;
    std::string flag;
    std::string value;
    CLI::Option* option = nullptr;
  };
  const Entry& find(const ParamSpec& spec) const;
  std::vector<std::unique_ptr<Entry>> entries_;
};

// The help text of a parameter: doc, unit, accepted values and default.
std::string describe(const ParamSpec& spec);

// Options of the tool itself, declared like the algorithm's parameters so that their checks
// and messages are the same.
namespace tool_params {
inline constexpr const ParamSpec& threads = run_params::threads;
// --rate and --max-rows are the file source's rate and max_rows, handed to it as they are.
inline constexpr const ParamSpec& rate = file_params::rate;
inline constexpr const ParamSpec& max_rows = file_params::max_rows;
}  // namespace tool_params

// The C-C estimate needs floor(n_min / t_max) >= 7 points per subseries; throws
// driftflow::Error naming --t-max and --n-min and what would fit.
void check_cc_fits(int n_min, int t_max);

// An output path given to `flag`: not empty, not a folder, not the input file. Throws
// driftflow::Error.
void check_output_path(const std::string& path, const std::string& flag, const std::string& input);
// check_output_path() for each output given (a path and its flag; an empty path is one not
// given), and no two of them one file in any spelling (o.csv, ./o.csv, $PWD/o.csv, before it
// exists too; two "-" are both standard output).
void check_output_paths(std::span<const std::pair<const std::string*, const char*>> outputs,
                        const std::string& input);

}  // namespace driftflow::cli
