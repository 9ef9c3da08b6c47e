/* A plugin built for another ABI major version: the loader must refuse it after reading
   abi_major, without calling anything else. Written in C, as the ABI is plain C. */
#include <driftflow/plugin.h>

static int must_not_be_called(driftflow_registrar* r, char* error, size_t size) {
  (void)r;
  (void)error;
  (void)size;
  __builtin_trap();
}

static const driftflow_plugin_info info = {
    99, 0, "bad_abi", "1.0.0", "an ABI from the future", must_not_be_called};

__attribute__((visibility("default"))) const driftflow_plugin_info* driftflow_plugin_entry(void) {
  return &info;
}
