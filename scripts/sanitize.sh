#!/usr/bin/env bash
# Builds driftflow with sanitizers and runs tests under them; any report fails the run.
#
#   bash scripts/sanitize.sh address   # AddressSanitizer + UndefinedBehaviorSanitizer, every test
#   bash scripts/sanitize.sh thread    # ThreadSanitizer: the pipeline, run, file-source and
#                                      # serial tests, and the signal fault test
#
# Under ThreadSanitizer the other fault tests take minutes each (the C-C fit runs some 30 times
# slower) and exercise no thread that those do not.
#
# Build folders: build-asan, build-tsan (RelWithDebInfo). Extra arguments go to ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
kind=${1:?usage: sanitize.sh address|thread [ctest arguments]}
shift
here=$(pwd)
case "$kind" in
  address) dir=build-asan ;;
  thread) dir=build-tsan ;;
  *) echo "sanitize.sh: address or thread, not '$kind'" >&2; exit 2 ;;
esac
werror=OFF
if [ -n "${CI:-}" ]; then werror=ON; fi
cmake -S . -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DDRIFTFLOW_SANITIZE="$kind" \
  -DDRIFTFLOW_WARNINGS_AS_ERRORS="$werror" >/dev/null
cmake --build "$dir"
# A report ends the program with an error; oneTBB's own reports are suppressed by name, each
# with its reason, in tests/sanitizers.
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:halt_on_error=1
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1:suppressions=$here/tests/sanitizers/ubsan.supp
export TSAN_OPTIONS=halt_on_error=1:second_deadlock_stack=1:suppressions=$here/tests/sanitizers/tsan.supp
if [ "$kind" = thread ]; then
  ctest --test-dir "$dir" --output-on-failure -j "$(nproc)" -R '^(pipeline|run|serial|file|fault: SIGINT)' "$@"
else
  ctest --test-dir "$dir" --output-on-failure -j "$(nproc)" "$@"
fi
