#!/usr/bin/env bash
# The installed package as a third party meets it. One step per call:
#
#   check.sh install BUILD_DIR PREFIX          cmake --install into a fresh PREFIX
#   check.sh cxx     PREFIX WORK INPUT GOLDEN  an outside CMake app via find_package(driftflow)
#   check.sh c       PREFIX WORK INPUT GOLDEN  a C program via pkg-config and the C API
#   check.sh plugin  PREFIX WORK SOURCE_DIR    plugins/despike built out of tree, its tests, and
#                                              its library used from a YAML pipeline
#   check.sh python  PREFIX PYTHON INPUT GOLDEN the installed Python package, imported from the
#                                              prefix alone, gives the golden outputs
#
# CXX and CC choose the compilers (default c++ and cc). Nothing here reads the build tree
# except the install step.
set -euo pipefail
step=$1
shift
generator=()
command -v ninja >/dev/null && generator=(-G Ninja)
cxx=${CXX:-c++}
cc=${CC:-cc}

case "$step" in
install)
  build=$1 prefix=$2
  rm -rf "$prefix"
  cmake --install "$build" --prefix "$prefix" >/dev/null
  echo "installed into $prefix:"
  (cd "$prefix" && find . -type f | sort | grep -v '/include/' | sed 's/^/  /')
  # What a user of the package needs, each in its place.
  for f in bin/driftflow include/driftflow/driftflow.hpp include/driftflow/driftflow.h \
    include/driftflow/plugin.h include/driftflow/version.h; do
    [ -f "$prefix/$f" ] || { echo "missing: $f" >&2; exit 1; }
  done
  for pattern in 'libdriftflow.so' 'driftflowConfig.cmake' 'driftflowConfigVersion.cmake' \
    'driftflowTargets.cmake' 'driftflow.pc' 'libdespike.so'; do
    [ -n "$(find "$prefix" -name "$pattern")" ] || { echo "missing: $pattern" >&2; exit 1; }
  done
  "$prefix/bin/driftflow" --version
  ;;
cxx)
  prefix=$1 work=$2 input=$3 golden=$4
  src=$(cd "$(dirname "$0")/cxx_app" && pwd)
  rm -rf "$work" && mkdir -p "$work"
  cmake -S "$src" -B "$work" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_PREFIX_PATH="$prefix" >"$work/configure.log" ||
    { cat "$work/configure.log"; exit 1; }
  cmake --build "$work" >"$work/build.log" || { cat "$work/build.log"; exit 1; }
  "$work/golden_check" "$input" "$golden"
  ;;
c)
  prefix=$1 work=$2 input=$3 golden=$4
  src=$(cd "$(dirname "$0")/c_app" && pwd)
  rm -rf "$work" && mkdir -p "$work"
  pc=$(find "$prefix" -name driftflow.pc -printf '%h\n' | head -n 1)
  flags=$(PKG_CONFIG_PATH="$pc" pkg-config --cflags --libs driftflow)
  echo "pkg-config --cflags --libs driftflow: $flags" | sed "s|$prefix|PREFIX|g"
  # shellcheck disable=SC2086
  "$cc" -std=c99 -Wall -Wextra -Wpedantic -Werror "$src/main.c" $flags -lm -o "$work/golden_check_c"
  "$work/golden_check_c" "$input" "$golden"
  ;;
plugin)
  prefix=$1 work=$2 source=$3
  rm -rf "$work" && mkdir -p "$work"
  work=$(cd "$work" && pwd -P)
  # A copy of the plugin's folder, alone: what a third party starts from.
  cp -r "$source/plugins/despike" "$work/despike"
  cmake -S "$work/despike" -B "$work/build" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_PREFIX_PATH="$prefix" \
    -DDESPIKE_TEST_DATA="$source/pipelines/data/mpu6050_static_test.csv" >"$work/configure.log" ||
    { cat "$work/configure.log"; exit 1; }
  cmake --build "$work/build" >"$work/build.log" || { cat "$work/build.log"; exit 1; }
  ctest --test-dir "$work/build" --output-on-failure >"$work/ctest.log" ||
    { cat "$work/ctest.log"; exit 1; }
  grep -E "tests passed|Skipped" "$work/ctest.log"
  # Every test of the plugin ran: none was skipped.
  if grep -q "(Skipped)" "$work/ctest.log"; then exit 1; fi
  # The shipped example pipeline, with its plugin replaced by the one just built.
  cp -r "$source/pipelines/despike_paper.yaml" "$source/pipelines/data" "$work/"
  "$prefix/bin/driftflow" run "$work/despike_paper.yaml" --quiet \
    --set "plugins[0]=$work/build/libdespike.so" --out "$work/out"
  # The report names the plugin that ran: the one built here.
  report="$work/out/out/despike-paper/report.json"
  grep -q "plugin despike 0.1.0, $work/build/libdespike.so" "$report" ||
    { echo "the report does not name $work/build/libdespike.so" >&2; exit 1; }
  echo "despike_paper.yaml ran with the plugin built here: $(grep -c . \
    "$work/out/out/despike-paper/mpu0.csv") lines out"
  ;;
python)
  prefix=$1 python=$2 input=$3 golden=$4
  # The package's folder under the prefix: lib/pythonX.Y/dist-packages (or site-packages).
  pkg=$(find "$prefix" -path '*-packages/driftflow/__init__.py' -printf '%h\n' | head -n 1)
  [ -n "$pkg" ] || { echo "missing: the Python package under $prefix" >&2; exit 1; }
  check=$(cd "$(dirname "$0")" && pwd)/python_app/golden_check.py
  # From another folder, with nothing of the build tree on the path.
  cd "$(mktemp -d)"
  PYTHONPATH="$(dirname "$pkg")" "$python" "$check" "$input" "$golden" | sed "s|$prefix|PREFIX|g"
  ;;
*)
  echo "unknown step $step" >&2
  exit 2
  ;;
esac
