# Precompiled headers for the three large targets (the library, the tool and the test program).
# Most of their sources include the same standard headers, Eigen/Core and the pipeline's headers,
# which take 2-3 s to compile before a line of the source itself. Each target compiles them
# once instead: a fifth to a quarter less compiler time in each of CI's three builds
# (docs/RELIABILITY.md).
#
# A precompiled header is read before each source, so a source that relies on it for a header
# it does not include still compiles; a build with -DDRIFTFLOW_PCH=OFF shows such a source.
option(DRIFTFLOW_PCH "Precompile the common headers of the library, the tool and the tests" ON)

# The standard headers that most sources of each target include, directly or through the
# public headers.
set(DRIFTFLOW_PCH_STD <algorithm> <array> <atomic> <cmath> <deque> <filesystem> <functional>
    <iomanip> <map> <memory> <optional> <span> <sstream> <string> <unordered_map> <variant>
    <vector>)

# driftflow_precompile(TARGET header...): the standard set and the given headers, precompiled
# for TARGET when DRIFTFLOW_PCH is on.
function(driftflow_precompile target)
  if(DRIFTFLOW_PCH)
    target_precompile_headers(${target} PRIVATE ${DRIFTFLOW_PCH_STD} ${ARGN})
    # clang writes the headers' times into its precompiled header and refuses it when a header
    # is newer, as in a fresh clone whose compilations ccache has cached from another.
    if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
      target_compile_options(${target} PRIVATE "SHELL:-Xclang -fno-pch-timestamp")
    endif()
  endif()
endfunction()
