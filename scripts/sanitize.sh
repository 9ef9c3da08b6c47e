#!/usr/bin/env bash
# Builds driftflow with sanitizers and runs tests under them; any report fails the run.
#
#   bash scripts/sanitize.sh address   # clang: AddressSanitizer + UndefinedBehaviorSanitizer,
#                                      # the suite but for the runs left to the release suite
#                                      # (below); also the build scripts/fuzz.sh runs
#   bash scripts/sanitize.sh thread    # g++: ThreadSanitizer, the pipeline, run, file-source and
#                                      # serial tests and the signal fault test
#
# address builds in build-asan with clang and libFuzzer's coverage instrumentation, so that one
# build serves both the suite and the fuzz targets (scripts/fuzz.sh reuses it). thread builds in
# build-tsan only the test program, from the threaded tests' files alone (tests/CMakeLists.txt),
# and what it runs (the tool, the example programs and the plugins): under ThreadSanitizer the
# other fault tests take minutes each (the C-C fit runs some 30 times slower) and exercise no
# thread that those do not.
#
# Both are RelWithDebInfo with line tables only (enough for a report's stack, and much quicker
# to compile than full debug information), and built from unity sources as scripts/build.sh
# builds (DRIFTFLOW_UNITY=OFF builds each source alone). Extra arguments go to ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
kind=${1:?usage: sanitize.sh address|thread [ctest arguments]}
shift
here=$(pwd)
jobs=$(nproc)
werror=OFF
if [ -n "${CI:-}" ]; then werror=ON; fi
unity=${DRIFTFLOW_UNITY:-ON}
launcher=()
if command -v ccache >/dev/null; then
  launcher=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
# What ccache needs to cache compilations that use a precompiled header (cmake/pch.cmake).
export CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime
export CCACHE_BASEDIR=$here
case "$kind" in
  address)
    dir=build-asan
    CC=clang CXX=clang++ cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -gline-tables-only -DNDEBUG" \
      "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O2 -gline-tables-only -DNDEBUG" \
      -DDRIFTFLOW_SANITIZE=address -DDRIFTFLOW_FUZZ=ON -DDRIFTFLOW_WARNINGS_AS_ERRORS="$werror" \
      -DCMAKE_UNITY_BUILD="$unity" "${launcher[@]}" >/dev/null
    # Everything: this is also the build in which clang compiles every source (with CI set,
    # its warnings are errors).
    cmake --build "$dir" -j "$jobs"
    ;;
  thread)
    dir=build-tsan
    cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -g1 -DNDEBUG" "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O2 -g1 -DNDEBUG" \
      -DDRIFTFLOW_SANITIZE=thread -DDRIFTFLOW_WARNINGS_AS_ERRORS="$werror" \
      -DCMAKE_UNITY_BUILD="$unity" "${launcher[@]}" >/dev/null
    cmake --build "$dir" -j "$jobs" --target driftflow_tests
    ;;
  *) echo "sanitize.sh: address or thread, not '$kind'" >&2; exit 2 ;;
esac
# A report ends the program with an error; oneTBB's own reports are suppressed by name, each
# with its reason, in tests/sanitizers.
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:halt_on_error=1
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1:suppressions=$here/tests/sanitizers/ubsan.supp
export TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1:suppressions=$here/tests/sanitizers/tsan.supp
if [ "$kind" = thread ]; then
  ctest --test-dir "$dir" --output-on-failure --timeout 900 -j "$jobs" -R '^(pipeline|run|serial|file|fault: SIGINT)' "$@"
else
  # Left to the release suite (scripts/test.sh runs them), each run there in full:
  # - the checks of text and builds, which run none of the library's code under the
  #   sanitizers (formatting, the house targets, a plugin configured and built out of tree);
  # - the documents' printed outputs, which the release build prints (the test skips itself
  #   here; 585 s under the sanitizers): the same commands run here, by the test that runs
  #   every command of the documents;
  # - the benchmarks and timing scripts (bench: ...): the kernels they time run here in their
  #   own tests (the scan against the brute force, the C-C kernel against the golden values)
  #   and the scripts run the tool as the CLI tests do.
  # The motion harness's long runs, every --help example and every command of the documents
  # run here too since the C-C fit's pair counts are left to ASan alone
  # (stages/cc_estimate/cc_estimate.cpp says why): they take 12-66 s each here, where they
  # took minutes before.
  ctest --test-dir "$dir" --output-on-failure --timeout 900 -j "$jobs" \
    -E '^(every C\+\+ source is clang-formatted|house: |install: |docs: every printed output|bench: )' "$@"
fi
