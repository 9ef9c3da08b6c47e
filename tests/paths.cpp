// The build's paths, the one source compiled with their values (tests/CMakeLists.txt).
//
// Why a source of their own: a path given to every source as a string literal lets GCC 12 know
// its length where it is joined to another string, and at some lengths of the checkout's path
// its -Warray-bounds then reports std::string's own copy as out of bounds: a false positive of
// GCC 12 and 13 in the operator+ the standard library inlines, met by other projects too
// (canonical/mir issue 2987). CI met it with the checkout at a path of 16 characters, where the
// ThreadSanitizer build compiles tests/support.cpp. Here the values are only stored; the other
// sources read them through pointers whose targets they cannot see.
#include "support.hpp"

namespace test::built {

const char* const source_dir = DRIFTFLOW_SOURCE_DIR;
const char* const shared_dir = DRIFTFLOW_SHARED_DIR;
const char* const cli = DRIFTFLOW_CLI;
const char* const example_compensate = DRIFTFLOW_EXAMPLE_COMPENSATE;
const char* const example_compensate_c = DRIFTFLOW_EXAMPLE_COMPENSATE_C;
const char* const example_bias_plugin = DRIFTFLOW_EXAMPLE_BIAS_PLUGIN;
const char* const library = DRIFTFLOW_LIBRARY;
const char* const test_plugin_dir = DRIFTFLOW_TEST_PLUGIN_DIR;
const char* const fixed_gain_plugin = DRIFTFLOW_FIXED_GAIN_PLUGIN;

}  // namespace test::built
