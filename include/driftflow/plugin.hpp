// Plugins: stage types and adaptive rules in shared libraries, loaded at run time.
//
// Writing one (see plugins/despike for a complete example):
//
//   #include <driftflow/plugin.hpp>
//   void register_stages(driftflow::PluginRegistrar& r) {
//     driftflow::StageType t;
//     t.name = "acme.despike";           // a dotted name keeps plugins apart
//     t.summary = "...";
//     t.params = {&window, &threshold};  // ParamSpec declarations with static storage
//     t.make_lane = [](const driftflow::ParamValues& v) { return std::make_unique<Despike>(v); };
//     r.add(std::move(t));
//   }
//   DRIFTFLOW_PLUGIN("acme", "1.0.0", "spike removal for serial glitches", register_stages)
//
// An adaptive rule is added the same way, with r.add_rule(RuleType) (see plugins/fixed_gain).
//
// and build it as a MODULE library linking driftflow::driftflow (driftflow_add_plugin() in the
// CMake package does both).
//
// Loading: load_plugin() finds a plugin by path or bare name (DRIFTFLOW_PLUGIN_PATH, then the
// install's plugin directory), checks its ABI and registers its stages into a registry; a YAML
// pipeline's `plugins:` list does the same.
//
// Threading: loading fills a registry and must not run concurrently with other users of that
// registry; different registries may be filled from different threads. Lifetime: a loaded
// plugin stays loaded until the program ends (its stage types, parameter declarations and code
// are referenced by registries and running stages), so nothing is ever unloaded.
#pragma once

#include <cstring>
#include <exception>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <driftflow/adaptive_rule.hpp>
#include <driftflow/error.hpp>
#include <driftflow/export.h>
#include <driftflow/plugin.h>
#include <driftflow/registry.hpp>

DRIFTFLOW_API_BEGIN

namespace driftflow {

// What register_stages() is given: adds stage types to the registry being filled, each with
// the plugin's origin ("plugin NAME VERSION, PATH").
class PluginRegistrar {
 public:
  explicit PluginRegistrar(driftflow_registrar* r) : registrar_(r) {}
  // Throws driftflow::Error when the registry already has a type of that kind and name,
  // naming both origins.
  void add(StageType type);
  // Adds an adaptive rule (include/driftflow/adaptive_rule.hpp), chosen with the akf stage's
  // `adaptive:`; its parameters become the akf stage's. Throws driftflow::Error for a rule
  // without a name or factory, or a bad declaration.
  void add_rule(RuleType rule);

 private:
  driftflow_registrar* registrar_;
};

// A plugin that was loaded.
struct PluginInfo {
  std::string name, version, description;
  std::filesystem::path path;       // the library, absolute
  std::vector<std::string> stages;  // the type names it registered
  std::vector<std::string> rules;   // the adaptive rules it registered
  std::string origin() const;       // "plugin NAME VERSION, PATH"
};

// A plugin that was refused, and why (not found, not a plugin, wrong ABI, a duplicate stage,
// its registration failed).
class PluginError : public Error {
 public:
  using Error::Error;
};

// The folders searched for a plugin given by bare name, in order: each entry of
// DRIFTFLOW_PLUGIN_PATH (':'-separated), then the plugin directory of the installed library
// (<libdir>/driftflow/plugins beside libdriftflow itself).
std::vector<std::filesystem::path> plugin_search_path();
std::filesystem::path installed_plugin_dir();

// Loads one plugin and registers its stage types into `registry`. `name` is a path (it holds a
// '/'; relative ones resolve against `base_dir`) or a bare file name looked up in
// plugin_search_path(), where "acme" also finds "libacme.so". Throws PluginError with the
// reason; a plugin refused for a duplicate stage adds nothing.
PluginInfo load_plugin(Registry& registry, const std::string& name,
                       const std::filesystem::path& base_dir = {});

// Every plugin in plugin_search_path() (files ending in .so), loaded into `registry`; the first
// of two files with the same name wins, as in a lookup by name.
struct PluginScan {
  std::vector<PluginInfo> loaded;
  std::vector<std::pair<std::filesystem::path, std::string>> refused;  // path, reason
};
PluginScan load_installed_plugins(Registry& registry);
// The same over the given folders.
PluginScan load_plugins_in(Registry& registry, const std::vector<std::filesystem::path>& dirs);

namespace detail {
template <class F>
int register_guarded(driftflow_registrar* r, char* error, std::size_t size, F&& f) noexcept {
  auto say = [&](const char* what) {
    if (error && size > 0) {
      std::strncpy(error, what, size - 1);
      error[size - 1] = '\0';
    }
  };
  try {
    PluginRegistrar registrar(r);
    f(registrar);
    return 0;
  } catch (const std::exception& e) {
    say(e.what());
  } catch (...) {
    say("register_stages threw something that is not a std::exception");
  }
  return 1;
}
}  // namespace detail

}  // namespace driftflow

// Defines the plugin's entry point. NAME, VERSION and DESCRIPTION are string literals;
// REGISTER is a function void(driftflow::PluginRegistrar&).
#define DRIFTFLOW_PLUGIN(NAME, VERSION, DESCRIPTION, REGISTER)                    \
  extern "C" __attribute__((visibility("default"))) const driftflow_plugin_info*  \
  driftflow_plugin_entry(void) {                                                  \
    static const driftflow_plugin_info info = {                                   \
        DRIFTFLOW_PLUGIN_ABI_MAJOR,                                               \
        DRIFTFLOW_PLUGIN_ABI_MINOR,                                               \
        NAME,                                                                     \
        VERSION,                                                                  \
        DESCRIPTION,                                                              \
        [](driftflow_registrar* r, char* error, size_t size) -> int {             \
          return ::driftflow::detail::register_guarded(r, error, size, REGISTER); \
        }};                                                                       \
    return &info;                                                                 \
  }

DRIFTFLOW_API_END
