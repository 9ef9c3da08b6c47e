// Reading and validating YAML pipelines.
#include <algorithm>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include <driftflow/compensator.hpp>
#include <driftflow/pipeline.hpp>
#include <driftflow/plugin.hpp>

#include "engine/source_list.hpp"
#include "engine/table.hpp"
#include "engine/text.hpp"
#include "engine/yaml_document.hpp"
#include "engine/yaml_override.hpp"
#include "source_file/file_source.hpp"

namespace driftflow {

namespace {

// The keys at the top of a pipeline file, beside sources, stages and sinks, and their
// declarations.
namespace pipeline_keys {
inline constexpr ParamSpec name{.name = "pipeline",
                                .type = ParamType::text,
                                .doc = "the pipeline's name, used in output paths as {pipeline}",
                                .required = true};
inline constexpr ParamSpec chunk_rows{.name = "chunk_rows",
                                      .type = ParamType::integer,
                                      .unit = "rows",
                                      .min = 16,
                                      .max = 1e7,
                                      .default_value = 4096,
                                      .doc = "rows per chunk passed through the graph at most"};
inline constexpr ParamSpec chunk_samples{
    .name = "chunk_samples",
    .type = ParamType::integer,
    .unit = "samples",
    .min = 16,
    .max = 1e9,
    .default_value = 16384,
    .doc = "samples per chunk (rows x the source's columns) at most; at least 64 rows"};
inline constexpr ParamSpec in_flight{
    .name = "in_flight",
    .type = ParamType::integer,
    .unit = "chunks",
    .min = 1,
    .max = 1024,
    .default_value = 4,
    .doc = "chunks per source in the graph at a time (bounds memory)"};
}  // namespace pipeline_keys

class Loader {
 public:
  Loader(std::string file, std::filesystem::path base_dir, const Registry& registry,
         std::set<std::string> overridden)
      : file_(std::move(file)),
        base_dir_(std::move(base_dir)),
        registry_(&registry),
        overridden_(std::move(overridden)) {}

  void problem(const YAML::Node& at, const std::string& path, const std::string& message) {
    std::string where;
    // A problem at or inside a value that --set gave is the setting's: the YAML file's line
    // would point at what the setting replaced. A problem of a whole entry that a --set changed
    // a key of (a stage's check: "tls_cert and tls_key go together") is the entry's, with the
    // settings named: it was once blamed on whichever setting came last.
    const std::string* setting = nullptr;
    std::string inside;
    for (const std::string& o : overridden_) {
      if (within(path, o)) {
        setting = &o;
        break;
      }
      if (within(o, path)) inside.append(inside.empty() ? "" : ", ").append("--set " + o);
    }
    if (setting) {
      where = "--set " + *setting;
      if (path != *setting && !path.empty()) where += ": " + path;
    } else {
      const YAML::Mark m = at.Mark();
      where = file_;
      if (m.line >= 0) {
        where += ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1);
      }
      if (!path.empty()) where += ": " + path;
      if (!inside.empty()) where += " (with " + inside + ")";
    }
    problems_.push_back(where + ": " + message);
  }

  // `inner` is `outer` or a path inside it (outer.key, outer[i]).
  static bool within(const std::string& inner, const std::string& outer) {
    if (outer.empty() || inner.rfind(outer, 0) != 0) return false;
    return inner.size() == outer.size() || inner[outer.size()] == '.' || inner[outer.size()] == '[';
  }

  std::string where(const YAML::Node& at, const std::string& path) const {
    const YAML::Mark m = at.Mark();
    // Appended piece by piece: GCC 12's -Wrestrict misfires on ":" + std::to_string(...) here.
    std::string w = file_;
    if (m.line >= 0) {
      w.append(":").append(std::to_string(m.line + 1));
      w.append(":").append(std::to_string(m.column + 1));
    }
    // "p.yaml:4:5: sources[0]", as problem() writes a place.
    return w.append(m.line >= 0 ? ": " : " ").append(path);
  }

  // A value of a parameter from a YAML node; nullopt after a problem.
  // `key`: where the key stands, for a value that is missing (its own position is the next
  // token's).
  std::optional<ParamValue> value(const ParamSpec& p, const YAML::Node& n, const std::string& path,
                                  const YAML::Node& key) {
    if (!n.IsDefined() || n.IsNull()) {
      problem(key, path, "has no value: expected " + type_text(p));
      return std::nullopt;
    }
    if (p.type == ParamType::text_list) {
      if (!n.IsSequence()) {
        problem(n, path, "expected a list of names, [a, b, c]");
        return std::nullopt;
      }
      std::vector<std::string> out;
      for (std::size_t i = 0; i < n.size(); ++i) {
        if (!n[i].IsScalar()) {
          problem(n[i], path + "[" + std::to_string(i) + "]", "expected a name");
          return std::nullopt;
        }
        out.push_back(n[i].Scalar());
      }
      if (out.empty()) {
        problem(n, path, "the list is empty");
        return std::nullopt;
      }
      return out;
    }
    if (!n.IsScalar()) {
      problem(n, path,
              "expected " + type_text(p) + (n.IsSequence() ? ", not a list" : ", not a map"));
      return std::nullopt;
    }
    try {
      return parse_param(p, n.Scalar());
    } catch (const Error& e) {
      problem(n, path, e.what());
      return std::nullopt;
    }
  }

  // One entry of `sources`, `stages` or `sinks`.
  std::optional<StageConfig> entry(const YAML::Node& n, const std::string& path, StageKind kind,
                                   const StageCheck& check) {
    if (!n.IsMap()) {
      problem(n, path, "expected a map with a type, like {type: ...}");
      return std::nullopt;
    }
    const YAML::Node type = n["type"];
    if (!type) {
      // yaml-cpp 0.7 reads a merge key (<<: *anchor) as a plain key named "<<", so the merged
      // type is not seen: say so rather than "no type".
      if (n["<<"]) {
        problem(n["<<"], path + ".<<",
                "YAML merge keys (<<) are not supported; write the entry's keys out");
      } else {
        problem(n, path, "no type");
      }
      return std::nullopt;
    }
    if (!type.IsScalar()) {
      problem(type, path + ".type", "expected a name");
      return std::nullopt;
    }
    const StageType* t = registry_->find(kind, type.Scalar());
    if (!t) {
      std::string msg = "unknown " + std::string(yaml_word(kind)) + " type '" + type.Scalar() +
                        "'; the nearest are " + join(registry_->nearest(kind, type.Scalar()), ", ");
      // Plugin stages have dotted names; only for those are the plugin folders looked through
      // (which loads every library there).
      const PluginInfo* p = type.Scalar().find('.') != std::string::npos
                                ? installed_provider(kind, type.Scalar())
                                : nullptr;
      if (p) {
        msg = "unknown " + std::string(yaml_word(kind)) + " type '" + type.Scalar() +
              "': the installed plugin " + p->name + " " + p->version + " (" + p->path.string() +
              ") has it; name it under plugins: [" + p->path.filename().string() + "]";
      }
      problem(type, path + ".type", msg);
      return std::nullopt;
    }
    StageConfig c;
    c.type = t;
    c.values = ParamValues(t->params);
    c.where = where(n, path);
    bool ok = true;
    std::map<std::string, std::string> seen;  // a parameter's name -> the key it was given as
    for (const YamlEntry& e : yaml_entries(n, *t, path)) {
      const YamlEntry* it = &e;
      const std::string& key = e.key;
      const std::string& kpath = e.path;
      const auto by_alias =
          std::find_if(t->params.begin(), t->params.end(),
                       [&](const ParamSpec* p) { return !p->alias.empty() && p->alias == key; });
      const std::string name = by_alias == t->params.end() ? key : std::string((*by_alias)->name);
      if (const auto [at, fresh] = seen.emplace(name, key); !fresh) {
        problem(it->first, kpath,
                at->second == key ? "given twice"
                                  : "given twice (as " + at->second + " and " + key + ")");
        ok = false;
        continue;
      }
      if (key == "type") continue;
      if (key == "<<") {
        problem(it->first, kpath,
                "YAML merge keys (<<) are not supported; write the entry's keys out");
        ok = false;
        continue;
      }
      const auto spec = std::find_if(t->params.begin(), t->params.end(), [&](const ParamSpec* p) {
        return p->name == key || (!p->alias.empty() && p->alias == key);
      });
      if (spec == t->params.end()) {
        std::vector<std::pair<std::size_t, std::string>> near;
        for (const ParamSpec* p : t->params)
          near.emplace_back(edit_distance(key, p->name), std::string(p->name));
        std::sort(near.begin(), near.end());
        std::string hint = t->params.empty() ? "; " + t->name + " takes no parameters"
                                             : "; did you mean '" + near.front().second + "'? (" +
                                                   t->name + " takes " + names_of(*t) + ")";
        problem(it->first, kpath, "unknown key '" + key + "'" + hint);
        ok = false;
        continue;
      }
      const auto v = value(**spec, it->second, kpath, it->first);
      if (v) {
        c.values.set(**spec, *v);
      } else {
        ok = false;
      }
    }
    for (const ParamSpec* p : t->params) {
      if (p->required && !c.values.given(*p)) {
        problem(n, path + "." + std::string(p->name), "missing: " + std::string(p->doc));
        ok = false;
      }
    }
    if (ok && t->check) {
      try {
        t->check(c.values, check);
      } catch (const Error& e) {
        problem(n, path, e.what());
        ok = false;
      }
    }
    if (!ok) return std::nullopt;
    return c;
  }

  static std::string names_of(const StageType& t) {
    std::vector<std::string> n;
    for (const ParamSpec* p : t.params) n.emplace_back(p->name);
    return join(n, ", ");
  }

  PipelineSpec load(const YAML::Node& root) {
    PipelineSpec spec;
    if (!root.IsMap()) {
      problem(root, "",
              "a pipeline is a map with the keys pipeline, prior, sources, stages, sinks");
      throw PipelineError(problems_);
    }
    static const std::vector<std::string> keys = {
        "pipeline",   "prior",         "sources",   "stages",  "sinks",
        "chunk_rows", "chunk_samples", "in_flight", "plugins", "model"};
    std::set<std::string> seen;
    for (auto it = root.begin(); it != root.end(); ++it) {
      const std::string key = it->first.Scalar();
      if (!seen.insert(key).second) problem(it->first, key, "given twice");
      if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
        std::vector<std::pair<std::size_t, std::string>> near;
        for (const std::string& k : keys) near.emplace_back(edit_distance(key, k), k);
        std::sort(near.begin(), near.end());
        problem(it->first, key,
                "unknown key '" + key + "'; did you mean '" + near.front().second +
                    "'? (a pipeline has " + join(keys, ", ") + ")");
      }
    }
    auto key_of = [&](const char* name) {
      for (auto it = root.begin(); it != root.end(); ++it) {
        if (it->first.Scalar() == name) return it->first;
      }
      return root;
    };
    if (const YAML::Node n = root["pipeline"]; !n) {
      problem(root, "pipeline", "missing: " + std::string(pipeline_keys::name.doc));
    } else if (const auto v = value(pipeline_keys::name, n, "pipeline", key_of("pipeline"))) {
      spec.name = std::get<std::string>(*v);
      try {
        check_plain_name(spec.name, "the pipeline's name");
      } catch (const Error& e) {
        problem(n, "pipeline", e.what());
      }
    }
    if (const YAML::Node n = root["prior"]) {
      if (const auto v = value(compensator_params::n_min, n, "prior", key_of("prior"))) {
        spec.n_min = static_cast<std::uint64_t>(std::get<double>(*v));
      }
    }
    if (const YAML::Node n = root["chunk_rows"]) {
      if (const auto v = value(pipeline_keys::chunk_rows, n, "chunk_rows", key_of("chunk_rows"))) {
        spec.chunk_rows = static_cast<std::size_t>(std::get<double>(*v));
      }
    }
    if (const YAML::Node n = root["chunk_samples"]) {
      if (const auto v =
              value(pipeline_keys::chunk_samples, n, "chunk_samples", key_of("chunk_samples"))) {
        spec.chunk_samples = static_cast<std::size_t>(std::get<double>(*v));
      }
    }
    if (const YAML::Node n = root["in_flight"]) {
      if (const auto v = value(pipeline_keys::in_flight, n, "in_flight", key_of("in_flight"))) {
        spec.in_flight = static_cast<std::size_t>(std::get<double>(*v));
      }
    }
    plugins(root["plugins"], spec);
    StageCheck check;
    check.n_min = spec.n_min;
    auto list = [&](const char* key, StageKind kind, std::vector<StageConfig>& out, bool required) {
      const YAML::Node n = root[key];
      if (!n) {
        if (required)
          problem(root, key,
                  std::string("missing: a list of ") + std::string(yaml_word(kind)) + "s");
        return;
      }
      if (!n.IsSequence()) {
        problem(n, key, "expected a list, each entry a map like {type: ...}");
        return;
      }
      if (required && n.size() == 0) problem(n, key, "the list is empty");
      for (std::size_t i = 0; i < n.size(); ++i) {
        const std::string path = std::string(key) + "[" + std::to_string(i) + "]";
        auto c = entry(n[i], path, kind, check);
        if (kind == StageKind::lane) {
          const YAML::Node type = n[i].IsMap() ? n[i]["type"] : YAML::Node();
          check.before.push_back(type && type.IsScalar() ? type.Scalar() : "");
          check.before_values.push_back(c ? c->values : ParamValues{});
        }
        if (c && kind == StageKind::source && c->type->name == "file") {
          std::optional<SourceListProblem> bad;
          const std::vector<StageConfig> files = expand_file_sources(*c, base_dir_, bad);
          if (bad) {
            const std::string at = path + "." + bad->key;
            problem(n[i][bad->key] ? n[i][bad->key] : n[i], at, bad->message);
          }
          out.insert(out.end(), files.begin(), files.end());
        } else if (c) {
          out.push_back(std::move(*c));
        }
      }
    };
    list("sources", StageKind::source, spec.sources, true);
    list("stages", StageKind::lane, spec.stages, false);
    list("sinks", StageKind::sink, spec.sinks, true);
    model_key(root["model"], spec);
    if (!problems_.empty()) throw PipelineError(problems_);
    return spec;
  }

  // `model: {load: DIR, save: DIR}`: saved models (engine/saved_model.hpp).
  void model_key(const YAML::Node& n, PipelineSpec& spec) {
    if (!n) return;
    if (!n.IsMap()) problem(n, "model", "expected a map like {load: DIR, save: DIR}");
    for (auto it = n.begin(); n.IsMap() && it != n.end(); ++it) {
      const std::string k = it->first.Scalar();
      if ((k != "load" && k != "save") || !it->second.IsScalar() || it->second.Scalar().empty()) {
        problem(it->first, "model." + k, "expected load: DIR or save: DIR, each a folder");
      } else {
        (k == "load" ? spec.model_load : spec.model_save) = it->second.Scalar();
      }
    }
  }

  // `plugins: [...]`: each is loaded into the pipeline's own copy of the registry, so its
  // stages are known to the entries below and the caller's registry is left as it was.
  void plugins(const YAML::Node& n, PipelineSpec& spec) {
    if (!n) return;
    if (!n.IsSequence()) {
      problem(n, "plugins", "expected a list of plugin files or names, like [libacme.so]");
      return;
    }
    auto own = std::make_shared<Registry>(*registry_);
    for (std::size_t i = 0; i < n.size(); ++i) {
      const std::string path = "plugins[" + std::to_string(i) + "]";
      if (!n[i].IsScalar() || n[i].Scalar().empty()) {
        problem(n[i], path, "expected a plugin's file name or path");
        continue;
      }
      try {
        spec.plugins.push_back(load_plugin(*own, n[i].Scalar(), base_dir_));
      } catch (const PluginError& e) {
        problem(n[i], path, e.what());
      }
    }
    registry_ = own.get();
    spec.registry = std::move(own);
  }

  // The installed plugin that has a type of this kind and name, for a hint; scanned once.
  const PluginInfo* installed_provider(StageKind kind, const std::string& name) {
    if (!scanned_) {
      scanned_ = true;
      scan_ = load_installed_plugins(installed_);
    }
    const StageType* t = installed_.find(kind, name);
    if (!t) return nullptr;
    for (const PluginInfo& p : scan_.loaded) {
      if (t->origin == p.origin()) return &p;
    }
    return nullptr;
  }

 private:
  std::string file_;
  std::filesystem::path base_dir_;
  const Registry* registry_;
  bool scanned_ = false;
  Registry installed_;
  PluginScan scan_;
  std::set<std::string> overridden_;
  std::vector<std::string> problems_;
};

PipelineSpec load(const std::string& text, const std::string& name,
                  const std::filesystem::path& base_dir, const Registry& registry,
                  const std::vector<std::string>& overrides, const std::filesystem::path& out_dir) {
  YAML::Node root = read_one_document(text, name);
  std::set<std::string> overridden;
  for (const std::string& o : overrides) overridden.insert(apply_override(root, o));
  Loader loader(name, base_dir, registry, overridden);
  PipelineSpec spec = loader.load(root);
  spec.base_dir = base_dir;
  spec.out_dir = out_dir.empty() ? base_dir : out_dir;
  // A model is read like an input, written like an output.
  if (spec.model_load.is_relative() && !spec.model_load.empty())
    spec.model_load = base_dir / spec.model_load;
  if (spec.model_save.is_relative() && !spec.model_save.empty())
    spec.model_save = spec.out_dir / spec.model_save;
  return spec;
}

}  // namespace

namespace {
// One line each, whatever the YAML held: a key or a message of yaml-cpp with a line break or a
// control byte in it is shown escaped, and a huge one cut short (found by fuzzing).
std::vector<std::string> one_line_each(std::vector<std::string> problems) {
  for (std::string& p : problems) p = excerpt(p, 2000);
  return problems;
}
}  // namespace

PipelineError::PipelineError(std::vector<std::string> problems)
    : PipelineError(one_line_each(std::move(problems)), 0) {}

PipelineError::PipelineError(std::vector<std::string> problems, int)
    : ArgumentError(join(problems, "\n")), problems_(std::move(problems)) {}

PipelineSpec load_pipeline(const std::filesystem::path& file, const Registry& registry,
                           const std::vector<std::string>& overrides,
                           const std::filesystem::path& out_dir) {
  // A folder opens as a stream that reads nothing: it was "the file is empty".
  if (std::error_code ec; std::filesystem::is_directory(file, ec))
    throw ArgumentError(file.string() + " is a folder: give the pipeline's YAML file");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw IoError("cannot open " + file.string());
  std::stringstream ss;
  ss << in.rdbuf();
  std::filesystem::path base = file.parent_path();
  if (base.empty()) base = ".";
  PipelineSpec spec = load(ss.str(), file.string(), base, registry, overrides, out_dir);
  spec.file = file;
  return spec;
}

PipelineSpec load_pipeline_text(const std::string& text, const std::string& name,
                                const std::filesystem::path& base_dir, const Registry& registry,
                                const std::vector<std::string>& overrides,
                                const std::filesystem::path& out_dir) {
  return load(text, name, base_dir, registry, overrides, out_dir);
}

}  // namespace driftflow
