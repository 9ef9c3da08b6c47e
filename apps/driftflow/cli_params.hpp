// Command-line flags generated from parameter declarations: the flag name, its help text,
// default and accepted range all come from the ParamSpec, and values are checked against it.
//
// Threading: used by the main thread while parsing. Lifetime: must outlive the CLI::App it
// registers flags on (CLI11 keeps pointers to the stored values).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <driftflow/params.hpp>

#include <CLI/CLI.hpp>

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
  // The given value or the default, checked against the declaration. Throws driftflow::Error
  // naming the flag. "auto" stands for the special value where the parameter has one.
  double number(const ParamSpec& spec) const;
  int integer(const ParamSpec& spec) const { return static_cast<int>(number(spec)); }
  int choice(const ParamSpec& spec) const;
  template <class Enum>
  Enum choice_as(const ParamSpec& spec) const {
    return static_cast<Enum>(choice(spec));
  }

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

}  // namespace driftflow::cli
