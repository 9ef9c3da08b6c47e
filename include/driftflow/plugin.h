/* The plugin ABI: what a driftflow plugin exports, in plain C.

   A plugin is a shared library with one exported function,

     const driftflow_plugin_info* driftflow_plugin_entry(void);

   returning a pointer to a static struct. The loader reads `abi_major` first and refuses the
   plugin, touching nothing else, when it differs from DRIFTFLOW_PLUGIN_ABI_MAJOR; it also
   refuses a plugin whose `abi_minor` is newer than its own (the plugin may rely on additions
   the loader lacks). Then it calls `register_stages`, which adds the plugin's stage types to
   the registry through the registrar (C++ plugins use driftflow/plugin.hpp, which wraps all of
   this in one macro).

   `register_stages` returns 0 on success. On failure it returns non-zero and writes a
   NUL-terminated reason of at most `error_size` bytes into `error`; it must not let an
   exception escape.

   Versioning: this struct is C, but what register_stages hands over is C++ (StageType with
   its std::function factories, ParamSpec, LaneStage): a plugin is tied to the compiler's C++
   ABI and to the driftflow it was built against. A change to this struct, to the stage
   interface (driftflow/stage.hpp) or to the registry types changes the ABI major; additions
   that old plugins do not see change the minor (1.1: adaptive rules, PluginRegistrar::add_rule).
   Independently, libdriftflow's soname carries
   its major and minor version (0.x), so a plugin linked against another release does not load
   at all, and the loader says so.

   Threading: the loader calls the entry point and register_stages from one thread, once per
   registry being filled. Lifetime: the struct and every string in it must live as long as the
   library is loaded; the loader never unloads a plugin. */
#ifndef DRIFTFLOW_PLUGIN_H
#define DRIFTFLOW_PLUGIN_H

#include <stddef.h>
#include <stdint.h>

#include <driftflow/export.h>

DRIFTFLOW_API_BEGIN

#define DRIFTFLOW_PLUGIN_ABI_MAJOR 1
#define DRIFTFLOW_PLUGIN_ABI_MINOR 1
/* The name of the entry point, for dlsym. */
#define DRIFTFLOW_PLUGIN_ENTRY_NAME "driftflow_plugin_entry"

#ifdef __cplusplus
extern "C" {
#endif

/* Opaque: the registry being filled, with the plugin's origin. */
typedef struct driftflow_registrar driftflow_registrar;

typedef struct driftflow_plugin_info {
  uint32_t abi_major;      /* DRIFTFLOW_PLUGIN_ABI_MAJOR when built; the first field in every ABI */
  uint32_t abi_minor;      /* DRIFTFLOW_PLUGIN_ABI_MINOR when built */
  const char* name;        /* the plugin's name: letters, digits, '-', '_', '.' */
  const char* version;     /* its own version, e.g. "1.2.0": no spaces, no ',' */
  const char* description; /* one line */
  int (*register_stages)(driftflow_registrar* registrar, char* error, size_t error_size);
} driftflow_plugin_info;

typedef const driftflow_plugin_info* (*driftflow_plugin_entry_fn)(void);

#ifdef __cplusplus
}
#endif

DRIFTFLOW_API_END

#endif
