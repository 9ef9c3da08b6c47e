#!/usr/bin/env bash
# Configures and builds driftflow in ./build (Release). Extra arguments go to `cmake --build`,
# e.g. `--target driftflow_cli`. With CI set, warnings are errors.
#
# Unity sources: each target's sources are compiled eight to a file, which takes a quarter (the
# whole release build in CI) to over half (the library and the tool alone) off a cold build's
# compiler time (docs/RELIABILITY.md, "CI and its budget"). For an edit-compile loop, where one
# changed source then recompiles its seven companions too, set DRIFTFLOW_UNITY=OFF.
set -euo pipefail
cd "$(dirname "$0")/.."
werror=OFF
if [ -n "${CI:-}" ]; then werror=ON; fi
unity=${DRIFTFLOW_UNITY:-ON}
# ccache, when installed (scripts/install-deps.sh installs it), makes a rebuild of unchanged
# sources nearly free, also in another clone of the repository.
launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
# What ccache needs to cache compilations that use a precompiled header (cmake/pch.cmake).
export CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime
export CCACHE_BASEDIR=$PWD
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DDRIFTFLOW_WARNINGS_AS_ERRORS="$werror" \
  -DCMAKE_UNITY_BUILD="$unity" "${launcher[@]}"
# As many compilers as cores: more only makes them fight for the two cores and for memory.
cmake --build build -j "$(nproc)" "$@"
