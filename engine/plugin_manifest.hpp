// A plugin's manifest, apart from the shared library it came in: what load_plugin() does once it
// has the struct the entry point returned. Internal to the library (and its fuzz target).
//
// Threading: as load_plugin(): one thread, the registry not used elsewhere meanwhile.
#pragma once

#include <filesystem>
#include <functional>

#include <driftflow/export.h>
#include <driftflow/plugin.h>
#include <driftflow/plugin.hpp>

DRIFTFLOW_INTERNAL_BEGIN

namespace driftflow {

// Checks the manifest (ABI versions, name, version, register_stages) and the stage types it
// registers (names, factories, parameter declarations: check_declaration()), into a registry of
// its own first, then adds them to `registry`. Throws PluginError naming `path`; a refusal made
// before any of the plugin's code ran calls `before_refusal` first (load_plugin() closes the
// library there).
PluginInfo register_plugin(Registry& registry, const driftflow_plugin_info* info,
                           const std::filesystem::path& path,
                           const std::function<void()>& before_refusal = {});

}  // namespace driftflow

DRIFTFLOW_INTERNAL_END
