#include "cli_params.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>
#include <stdexcept>

#include <driftflow/adaptive_rule.hpp>
#include <driftflow/cc_estimate.hpp>
#include <driftflow/error.hpp>

#include "analysis/prior_estimate.hpp"
#include "engine/output_file.hpp"
#include "source_file/csv.hpp"

namespace driftflow::cli {

std::string describe(const ParamSpec& spec) {
  std::string s(spec.doc);
  if (!spec.unit.empty()) {
    s += " [";
    s += spec.unit;
    s += "]";
  }
  s += "; " + range_text(spec) + "; default " + default_text(spec);
  if (spec.type != ParamType::choice && spec.has_special) {
    s += " (";
    s += spec.special_doc;
    s += ")";
  }
  return s;
}

void ParamFlags::add(CLI::App& app, const ParamSpec& spec, std::string flag) {
  if (flag.empty()) {
    flag = std::string(spec.name);
    for (char& c : flag) c = c == '_' ? '-' : c;
  }
  auto e = std::make_unique<Entry>();
  e->spec = &spec;
  e->flag = "--" + flag;
  const char* type = spec.type == ParamType::integer ? "INT"
                     : spec.type == ParamType::real  ? "NUM"
                     : spec.type == ParamType::text  ? "NAME"
                                                     : "CHOICE";
  std::string names = e->flag;
  if (!spec.alias.empty()) {
    // The older name still works; --help shows both.
    std::string old(spec.alias);
    for (char& c : old) c = c == '_' ? '-' : c;
    names += ",--" + old;
  }
  e->option = app.add_option(names, e->value, describe(spec))->type_name(type);
  entries_.push_back(std::move(e));
}

const ParamFlags::Entry& ParamFlags::find(const ParamSpec& spec) const {
  for (const auto& e : entries_) {
    if (e->spec == &spec) return *e;
  }
  throw std::logic_error("parameter " + std::string(spec.name) + " has no flag");
}

std::string ParamFlags::flag_named(std::string_view name) const {
  // By the declaration's name, or by the flag's own ("clip_apply" for --clip-apply, whose
  // declaration is outlier_clip's "apply").
  std::string flag = "--" + std::string(name);
  std::replace(flag.begin(), flag.end(), '_', '-');
  for (const auto& e : entries_) {
    if (e->spec->name == name || e->flag == flag) return e->flag;
  }
  return {};
}

bool ParamFlags::given(const ParamSpec& spec) const {
  return find(spec).option->count() > 0;
}

double ParamFlags::number(const ParamSpec& spec) const {
  const Entry& e = find(spec);
  if (!given(spec)) return param_default<double>(spec);
  if (e.value == "auto") {
    if (!spec.has_special)
      throw Error(e.flag + ": 'auto' is not accepted; expected " + range_text(spec));
    return spec.special_value;
  }
  const std::optional<double> parsed = csv::parse_number(e.value);  // decimal only, no hex
  if (!parsed) {
    throw Error(e.flag + ": '" + e.value + "' is not a number; expected " + range_text(spec));
  }
  const double v = *parsed;
  try {
    check_given(spec, v);
  } catch (const Error& err) {
    throw Error(e.flag + ": " + err.what());
  }
  return v;
}

int ParamFlags::choice(const ParamSpec& spec) const {
  const Entry& e = find(spec);
  if (!given(spec)) return static_cast<int>(spec.default_value);
  const int i = choice_index(spec, e.value);
  if (i < 0) throw Error(e.flag + ": '" + e.value + "' is not " + range_text(spec));
  return i;
}

std::string ParamFlags::text(const ParamSpec& spec) const {
  return given(spec) ? find(spec).value : std::string(spec.default_string);
}

std::string ParamFlags::rule(const ParamSpec& spec) const {
  const std::string name = text(spec);
  try {
    rule_type(name);
  } catch (const Error& err) {
    throw Error(find(spec).flag + ": " + err.what());
  }
  return name;
}

void check_cc_fits(int n_min, int t_max) {
  std::string note;
  t_max_for(n_min, t_max, Spelling::flags, note);
}

void check_output_path(const std::string& path, const std::string& flag, const std::string& input) {
  namespace fs = std::filesystem;
  if (path.empty()) throw Error(flag + ": the path is empty");
  if (path.back() == '/') throw Error(flag + " " + path + " ends in '/': give a file name");
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    throw Error(flag + " " + path + " is a folder; give a file name");
  }
  if (fs::exists(path, ec) && fs::equivalent(path, input, ec)) {
    throw Error(flag + " " + path + " is the input file; choose another name");
  }
}

void check_output_paths(std::span<const std::pair<const std::string*, const char*>> outputs,
                        const std::string& input) {
  // "-" is standard output, as the commands write it.
  const auto identity = [](const std::string& p) {
    return output_identity(p == "-" ? std::string("/dev/stdout") : p);
  };
  for (std::size_t i = 0; i < outputs.size(); ++i) {
    const auto& [path, flag] = outputs[i];
    if (path->empty()) continue;
    check_output_path(*path, flag, input);
    for (std::size_t j = 0; j < i; ++j) {
      if (!outputs[j].first->empty() && identity(*path) == identity(*outputs[j].first))
        throw Error(std::string(flag) + " and " + outputs[j].second + " name the same file");
    }
  }
}

}  // namespace driftflow::cli
