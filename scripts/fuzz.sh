#!/usr/bin/env bash
# Builds the fuzz targets with clang as libFuzzer programs (with AddressSanitizer and
# UndefinedBehaviorSanitizer) and runs each for a bounded time, one per core at a time; any
# crash, sanitizer report or broken invariant fails the run and leaves the input that caused it
# in build-asan/findings/.
#
#   bash scripts/fuzz.sh                 # every target, 60 s each
#   bash scripts/fuzz.sh 300 csv         # one target, 5 minutes
#
# Seeds: the committed corpus of each target (tests/fuzz/corpus/TARGET, which also holds every
# input that once found a bug: add a finding there and it becomes a regression test), and for
# the CSV reader the first lines of each file in ../shared/data when it is there. The inputs a
# run discovers stay in build-asan/corpus/ for the next run; they are not committed.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then targets=(csv pipeline_yaml serial_lines plugin_manifest); fi
here=$(pwd)
# The clang build of scripts/sanitize.sh address (AddressSanitizer, UndefinedBehaviorSanitizer
# and libFuzzer's coverage): made by it when missing, else brought up to date (nothing to do
# right after it, as in CI).
dir=build-asan
if [ ! -f "$dir/CMakeCache.txt" ] || ! grep -q '^DRIFTFLOW_FUZZ:BOOL=ON' "$dir/CMakeCache.txt"; then
  bash scripts/sanitize.sh address -R '^fuzz corpus'
else
  cmake --build "$dir" -j "$(nproc)"
fi
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:halt_on_error=1
export UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1:suppressions=$here/tests/sanitizers/ubsan.supp
mkdir -p "$dir/findings"
# One target per core at a time: each libFuzzer run is a single process, so on 2 cores two
# targets fuzz side by side for their full time each and the step takes half as long.
fuzz_one() {
  local t=$1 work="$dir/corpus/$1" max_len=4096
  mkdir -p "$work"
  if [ "$t" = csv ] && [ -d ../shared/data ]; then
    # The first 40 lines of each real recording, behind an options byte of 0 (comma, strict off).
    find ../shared/data -name '*.csv' | sort | while read -r f; do
      name=$(echo "$f" | tr '/' '_')
      { printf '\0'; head -n 40 "$f"; } >"$work/shared-$name"
    done
  fi
  if [ "$t" = csv ]; then max_len=16384; fi
  "$dir/tests/fuzz/driftflow_fuzz_$t" "$work" "tests/fuzz/corpus/$t" \
    -max_total_time="$seconds" -max_len="$max_len" -timeout=10 -rss_limit_mb=2048 \
    -artifact_prefix="$dir/findings/$t-" -print_final_stats=1 2>"$dir/fuzz-$t.log"
}
# Prints a finished target's verdict; 1 if it failed.
verdict() {
  local t=$1 rc=$2
  if [ "$rc" -ne 0 ]; then
    echo "fuzz: $t FAILED; the input is in $dir/findings/, the log in $dir/fuzz-$t.log" >&2
    tail -n 40 "$dir/fuzz-$t.log" >&2
    return 1
  fi
  grep -E '^stat::number_of_executed_units|^stat::new_units_added' "$dir/fuzz-$t.log" |
    sed "s/^/fuzz: $t: /"
  grep -E '^#[0-9]+ +DONE' "$dir/fuzz-$t.log" | sed "s/^/fuzz: $t: /" || true
}
status=0
parallel=$(nproc)
for ((i = 0; i < ${#targets[@]}; i += parallel)); do
  batch=("${targets[@]:i:parallel}")
  pids=()
  for t in "${batch[@]}"; do
    echo "fuzz: $t for $seconds s"
    fuzz_one "$t" &
    pids+=($!)
  done
  for k in "${!batch[@]}"; do
    rc=0
    wait "${pids[$k]}" || rc=$?
    verdict "${batch[$k]}" "$rc" || status=1
  done
done
exit $status
