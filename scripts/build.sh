#!/usr/bin/env bash
# Configures and builds driftflow in ./build (Release). Extra arguments go to `cmake --build`,
# e.g. `--target driftflow_cli`. With CI set, warnings are errors.
set -euo pipefail
cd "$(dirname "$0")/.."
werror=OFF
if [ -n "${CI:-}" ]; then werror=ON; fi
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DDRIFTFLOW_WARNINGS_AS_ERRORS="$werror"
cmake --build build "$@"
