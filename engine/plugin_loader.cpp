// Loading plugins: find the library, check it is a driftflow plugin of our ABI, register its
// stage types, and say exactly why when any of that fails.
#include <algorithm>
#include <cstdlib>
#include <dlfcn.h>
#include <set>

#include <driftflow/akf_psr.hpp>
#include <driftflow/plugin.hpp>
#include <driftflow/version.hpp>

#include "engine/plugin_manifest.hpp"
#include "engine/table.hpp"
#include "engine/text.hpp"

// The registrar handed to a plugin: the registry it fills and the origin its types get.
struct driftflow_registrar {
  driftflow::Registry* registry;
  std::string origin;
  std::vector<driftflow::RuleType> rules;  // added to the rule table once all is well
};

namespace driftflow {

namespace fs = std::filesystem;

namespace {

// A plugin's parameter declarations, as the program relies on them later: none null, each
// well formed, no name twice. `what` names their owner in the message.
void check_declarations(const std::string& what, const std::vector<const ParamSpec*>& params) {
  for (std::size_t i = 0; i < params.size(); ++i) {
    const ParamSpec* p = params[i];
    if (!p) throw Error(what + " declares a null parameter");
    try {
      check_declaration(*p);
    } catch (const Error& e) {
      throw Error(what + ": " + e.what());
    }
    for (std::size_t k = 0; k < i; ++k) {
      if (params[k]->name == p->name) {
        throw Error(what + " declares parameter " + std::string(p->name) + " twice");
      }
    }
  }
}

}  // namespace

void PluginRegistrar::add(StageType type) {
  // What the program will rely on later is checked now, with the stage named.
  check_plain_name(type.name, "a stage type's name");
  const std::string what = std::string(yaml_word(type.kind)) + " type '" + type.name + "'";
  const bool factory = (type.kind == StageKind::lane && type.make_lane) ||
                       (type.kind == StageKind::source && type.make_source) ||
                       (type.kind == StageKind::sink && type.make_sink);
  const char* field = type.kind == StageKind::lane     ? "make_lane"
                      : type.kind == StageKind::source ? "make_source"
                                                       : "make_sink";
  if (!factory) throw Error(what + " has no factory for its kind (" + field + " is empty)");
  check_declarations(what, type.params);
  type.origin = registrar_->origin;
  registrar_->registry->add(std::move(type));
}

void PluginRegistrar::add_rule(RuleType rule) {
  check_plain_name(rule.name, "an adaptive rule's name");
  const std::string what = "adaptive rule '" + rule.name + "'";
  if (!rule.make) throw Error(what + " has no factory (make is empty)");
  check_declarations(what, rule.params);
  for (const ParamSpec* p : rule.params) {
    for (const ParamSpec* a : akf_params::all) {
      if (a->name == p->name)
        throw Error(what + " declares parameter " + std::string(p->name) +
                    ", which the akf stage has already");
    }
  }
  rule.origin = registrar_->origin;
  registrar_->rules.push_back(std::move(rule));
}

std::string PluginInfo::origin() const {
  return "plugin " + name + " " + version + ", " + path.string();
}

fs::path installed_plugin_dir() {
  // The folder of this library, found from one of its own functions: the install's libdir, or
  // the build tree's lib/, which is laid out the same.
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&installed_plugin_dir), &info) == 0 || !info.dli_fname)
    return {};
  std::error_code ec;
  fs::path lib = fs::weakly_canonical(fs::path(info.dli_fname), ec);
  if (ec) lib = info.dli_fname;
  return lib.parent_path() / DRIFTFLOW_PLUGIN_SUBDIR;
}

std::vector<fs::path> plugin_search_path() {
  std::vector<fs::path> dirs;
  if (const char* env = std::getenv("DRIFTFLOW_PLUGIN_PATH")) {
    std::string s = env;
    std::size_t start = 0;
    while (start <= s.size()) {
      const std::size_t end = std::min(s.find(':', start), s.size());
      if (end > start) dirs.emplace_back(s.substr(start, end - start));
      start = end + 1;
    }
  }
  if (fs::path d = installed_plugin_dir(); !d.empty()) dirs.push_back(d);
  return dirs;
}

namespace {

// The file a plugin name stands for; `searched` collects every place looked at.
fs::path find_plugin(const std::string& name, const fs::path& base_dir,
                     std::vector<std::string>& searched) {
  std::error_code ec;
  if (name.find('/') != std::string::npos) {
    fs::path p = name;
    if (p.is_relative() && !base_dir.empty()) p = base_dir / p;
    searched.push_back(p.string());
    if (fs::is_directory(p, ec)) {
      throw PluginError("plugin '" + name + "': " + p.string() +
                        " is a folder, not a plugin's .so file; name the file in it, or put the "
                        "folder in DRIFTFLOW_PLUGIN_PATH and give the plugin's name");
    }
    return fs::is_regular_file(p, ec) ? p : fs::path();
  }
  std::vector<std::string> files = {name};
  if (!name.ends_with(".so") && name.find(".so.") == std::string::npos) {
    files.push_back("lib" + name + ".so");
    files.push_back(name + ".so");
  }
  for (const fs::path& dir : plugin_search_path()) {
    for (const std::string& f : files) {
      const fs::path p = dir / f;
      searched.push_back(p.string());
      if (fs::is_regular_file(p, ec)) return p;
    }
  }
  return {};
}

std::string text_or(const char* s, const char* fallback) {
  return s ? s : fallback;
}

}  // namespace

PluginInfo load_plugin(Registry& registry, const std::string& name, const fs::path& base_dir) {
  if (name.empty()) throw PluginError("a plugin's name is empty");
  std::vector<std::string> searched;
  fs::path path = find_plugin(name, base_dir, searched);
  if (path.empty()) {
    std::string msg = "plugin '" + name + "' not found; looked for ";
    msg += searched.empty() ? "nothing (no plugin folders: set DRIFTFLOW_PLUGIN_PATH)"
                            : join(searched, ", ");
    throw PluginError(msg);
  }
  std::error_code ec;
  if (fs::path c = fs::canonical(path, ec); !ec) path = c;
  const std::string where = path.string();

  dlerror();
  // RTLD_LOCAL: two plugins' own symbols cannot clash; RTLD_NOW: a missing symbol shows here
  // rather than in the middle of a run.
  void* handle = dlopen(where.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const std::string e = text_or(dlerror(), "unknown reason");
    if (e.find("libdriftflow.so") != std::string::npos) {
      // A plugin of another driftflow: its soname (0.x: the minor version) is not this one.
      throw PluginError(where + ": built against another driftflow (" + e +
                        "); rebuild it against this driftflow " DRIFTFLOW_VERSION_STRING);
    }
    if (e.find("invalid ELF header") != std::string::npos ||
        e.find("file too short") != std::string::npos) {
      throw PluginError(where + ": not a driftflow plugin: not a shared library (" + e + ")");
    }
    throw PluginError(where + ": cannot be loaded (" + e + ")");
  }
  void* sym = dlsym(handle, DRIFTFLOW_PLUGIN_ENTRY_NAME);
  if (!sym) {
    dlclose(handle);
    throw PluginError(where + ": not a driftflow plugin: it exports no " DRIFTFLOW_PLUGIN_ENTRY_NAME
                              " function");
  }
  auto entry = reinterpret_cast<driftflow_plugin_entry_fn>(sym);
  return register_plugin(registry, entry(), path, [&] { dlclose(handle); });
}

PluginInfo register_plugin(Registry& registry, const driftflow_plugin_info* info,
                           const fs::path& path, const std::function<void()>& before_refusal) {
  const std::string where = path.string();
  // Refused before any of its code registered anything: the library may be closed again.
  auto refuse = [&](const std::string& why) -> PluginError {
    if (before_refusal) before_refusal();
    return PluginError(where + ": " + why);
  };
  if (!info) throw refuse("not a driftflow plugin: " DRIFTFLOW_PLUGIN_ENTRY_NAME " returned null");
  // The major version first: with another major nothing else in the struct can be trusted.
  if (info->abi_major != DRIFTFLOW_PLUGIN_ABI_MAJOR) {
    throw refuse("built for plugin ABI " + std::to_string(info->abi_major) +
                 ", this driftflow has ABI " + std::to_string(DRIFTFLOW_PLUGIN_ABI_MAJOR) +
                 " (the major versions must be equal): rebuild it against this driftflow");
  }
  if (info->abi_minor > DRIFTFLOW_PLUGIN_ABI_MINOR) {
    throw refuse("built for plugin ABI " + std::to_string(info->abi_major) + "." +
                 std::to_string(info->abi_minor) + ", newer than this driftflow's " +
                 std::to_string(DRIFTFLOW_PLUGIN_ABI_MAJOR) + "." +
                 std::to_string(DRIFTFLOW_PLUGIN_ABI_MINOR) + ": update driftflow");
  }
  if (!info->register_stages) throw refuse("not a driftflow plugin: no register_stages function");
  PluginInfo out;
  out.name = text_or(info->name, "");
  out.version = text_or(info->version, "");
  out.description = text_or(info->description, "");
  out.path = path;
  try {
    check_plain_name(out.name, "a plugin's name");
  } catch (const Error& e) {
    throw refuse(e.what());
  }
  if (out.version.empty() || out.version.find_first_of(", \t\n") != std::string::npos)
    throw refuse("the plugin's version '" + excerpt(out.version) +
                 "' is empty or holds a space or ','");

  // Registered into a registry of its own first, so a refused plugin adds nothing.
  Registry mine;
  driftflow_registrar r{&mine, out.origin(), {}};
  char error[1024] = "";
  if (info->register_stages(&r, error, sizeof error) != 0) {
    // The reason is the plugin's text: NUL-terminated within the buffer whatever it wrote.
    error[sizeof error - 1] = '\0';
    throw PluginError(where + ": plugin " + out.name + " " + out.version +
                      " could not register its stages: " +
                      (error[0] ? excerpt(error, 300) : std::string("no reason given")));
  }
  const std::vector<const StageType*> types = mine.all();
  if (types.empty() && r.rules.empty())
    throw PluginError(where + ": plugin " + out.name + " registers no stage and no rule");
  // Every refusal first, so a refused plugin adds nothing.
  for (const RuleType& rule : r.rules) {
    const RuleType* have = find_rule(rule.name);
    if (have && have->origin != rule.origin) {
      throw PluginError(where + ": adaptive rule '" + rule.name + "' of plugin " + out.name + " " +
                        out.version + " is already registered by " + have->origin);
    }
    out.rules.push_back(rule.name);
  }
  // A rule's parameters join the registry's akf stage, when it has one (a registry of plugins
  // alone, as for the hints of unknown types, has none): a name the stage has already, from
  // another declaration, refuses the plugin.
  const StageType* akf = registry.find(StageKind::lane, "akf");
  for (const RuleType& rule : r.rules) {
    for (const ParamSpec* p : akf ? rule.params : std::vector<const ParamSpec*>{}) {
      for (const ParamSpec* have : akf->params) {
        if (have != p && have->name == p->name) {
          const RuleType* owner = rule_declaring(*have);
          throw PluginError(
              where + ": adaptive rule '" + rule.name + "' of plugin " + out.name + " " +
              out.version + " declares parameter " + std::string(p->name) +
              ", which the akf stage has already" +
              (owner ? " (from adaptive rule " + owner->name + ", " + owner->origin + ")"
                     : std::string()));
        }
      }
    }
  }
  // The same library loaded again into the same registry: its stages are there.
  bool all_there = true;
  for (const StageType* t : types) {
    const StageType* have = registry.find(t->kind, t->name);
    if (!have || have->origin != t->origin) all_there = false;
    out.stages.push_back(t->name);
  }
  if (!all_there) {
    for (const StageType* t : types) {
      if (const StageType* have = registry.find(t->kind, t->name)) {
        throw PluginError(where + ": " + std::string(yaml_word(t->kind)) + " type '" + t->name +
                          "' of plugin " + out.name + " " + out.version +
                          " is already registered by " + have->origin);
      }
    }
    for (const StageType* t : types) registry.add(*t);
  }
  // Its rules: their parameters join this registry's akf stage (again: nothing), the rules the
  // table of every program's rules (again: nothing). Nothing here can refuse any more.
  for (const RuleType& rule : r.rules) {
    if (akf) registry.add_params(StageKind::lane, "akf", rule.params, rule.origin);
    add_rule(rule);
  }
  return out;
}

PluginScan load_installed_plugins(Registry& registry) {
  return load_plugins_in(registry, plugin_search_path());
}

PluginScan load_plugins_in(Registry& registry, const std::vector<fs::path>& dirs) {
  PluginScan scan;
  std::set<std::string> names;
  for (const fs::path& dir : dirs) {
    std::error_code ec;
    std::vector<fs::path> files;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
      const fs::path p = it->path();
      if (p.filename().string().ends_with(".so") && fs::is_regular_file(p, ec)) files.push_back(p);
    }
    std::sort(files.begin(), files.end());
    for (const fs::path& p : files) {
      if (!names.insert(p.filename().string()).second) continue;
      try {
        scan.loaded.push_back(load_plugin(registry, fs::absolute(p).string()));
      } catch (const PluginError& e) {
        scan.refused.emplace_back(p, e.what());
      }
    }
  }
  return scan;
}

}  // namespace driftflow
