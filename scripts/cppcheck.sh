#!/usr/bin/env bash
# Static analysis: cppcheck on every source (library, stages, tool, plugins, tests), its
# warning, performance and portability checks. Any finding fails; the suppressions, each with
# its reason, are in .cppcheck-suppressions.
set -euo pipefail
cd "$(dirname "$0")/.."
# version.hpp is made when the build is configured.
if [ ! -f build/include/driftflow/version.hpp ]; then
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
fi
cppcheck --version
cppcheck --enable=warning,performance,portability --std=c++20 --inline-suppr --error-exitcode=1 \
  --quiet --suppressions-list=.cppcheck-suppressions -j "$(nproc)" \
  -I include -I stages -I . -I build/include engine stages analysis bindings apps plugins include tests
echo "cppcheck: no findings"
