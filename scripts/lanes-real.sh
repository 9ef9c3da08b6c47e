#!/usr/bin/env bash
# Lanes in parallel on real recordings: the 30 lanes of ten Memsense MS-IMU3025 recordings
# (rec00..rec09 of the shared data set beside the checkout, 3 axes x 13,000 rows at 250 Hz;
# skipped when absent) in one `driftflow run` pipeline, the paper's filter (adaptive none, so
# every sample searches its neighbours; tau and m by the C-C method per lane), on 2 threads,
# against the sum of the lanes' own times: each recording run alone on 1 thread, summed, then
# halved. The 2-thread run should take at most 1.1 times that (no lane waits on another).
# Peak resident memory of the 30-lane run and of one recording's 3 lanes gives the memory per
# lane. Each time is the median of RUNS runs.
#
#   bash scripts/lanes-real.sh [RUNS=3] [ADAPTIVE=none]
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=scripts/median.sh
source scripts/median.sh
runs=${1:-3}
adaptive=${2:-none}
tool=${DRIFTFLOW_TOOL:-build/driftflow}
[ -x "$tool" ] || bash scripts/build.sh --target driftflow_cli >/dev/null
command -v /usr/bin/time >/dev/null || { echo "lanes-real: needs GNU time (apt-get install time)" >&2; exit 1; }
# (Not through `cd` in a command substitution: under set -e its failure, when the data set is
# absent, ended the script before it could say so.)
dir=${DRIFTFLOW_SHARED:-../shared}/data/memsense_ansfl_rapidgyrocal
if [ ! -f "$dir/memsense_test_rec00.csv" ]; then
  echo "lanes-real: $dir not found: skipped (the shared data set is not beside the checkout)"
  exit 0
fi
dir=$(cd "$dir" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# The paper's filter clips every sample (its experiment); a rule that lets motion through
# cannot run behind such a clip, and clips the prior only.
clip=""
[ "$adaptive" != none ] || clip=", apply: stream"

# pipeline FILE RECORDINGS...: one file source per recording, the paper's chain, a csv sink
pipeline() {
  local out=$1
  shift
  {
    echo "pipeline: lanes-real"
    echo "prior: 5000"
    echo "sources:"
    for r in "$@"; do
      echo "  - {type: file, path: $dir/memsense_test_$r.csv, device: $r, columns: [ch0_dps, ch1_dps, ch2_dps]}"
    done
    echo "stages:"
    echo "  - {type: outlier_clip$clip}"
    echo "  - {type: normalise}"
    echo "  - {type: cc_estimate}"
    echo "  - {type: neighbours}"
    echo "  - {type: akf, transition: paper, adaptive: $adaptive}"
    echo "sinks: [{type: csv, path: \"out/{device}.csv\"}]"
  } >"$out"
}
recs=(rec00 rec01 rec02 rec03 rec04 rec05 rec06 rec07 rec08 rec09)
pipeline "$work/all.yaml" "${recs[@]}"

# timed YAML THREADS: wall seconds; peak RSS in MB into $work/rss, CPU seconds into $work/cpu
timed() {
  /usr/bin/time -f '%e %M %U %S' -o "$work/time.txt" "$tool" run "$1" --threads "$2" --quiet \
    --out "$work"
  awk '{ printf "%.2f\n", $1 }' "$work/time.txt"
  awk '{ printf "%.1f\n", $2 / 1024 }' "$work/time.txt" >"$work/rss"
  awk '{ printf "%.2f\n", $3 + $4 }' "$work/time.txt" >"$work/cpu"
}

sum_alone=0
rss_one=0
for r in "${recs[@]}"; do
  pipeline "$work/$r.yaml" "$r"
  t=()
  for ((k = 0; k < runs; k++)); do t+=("$(timed "$work/$r.yaml" 1)"); done
  m=$(median "${t[@]}")
  rss_one=$(cat "$work/rss")
  sum_alone=$(awk -v a="$sum_alone" -v b="$m" 'BEGIN { print a + b }')
done
t1=() t2=() c1=()
for ((k = 0; k < runs; k++)); do
  t1+=("$(timed "$work/all.yaml" 1)")
  c1+=("$(cat "$work/cpu")")
  t2+=("$(timed "$work/all.yaml" 2)")
done
rss_all=$(cat "$work/rss")
a=$(median "${t1[@]}") b=$(median "${t2[@]}") c=$(median "${c1[@]}")
# The 1-thread run's CPU time counts the work of its reading and writing threads too, which run
# beside the worker on the second core there and compete with the workers on 2 threads.
awk -v s="$sum_alone" -v a="$a" -v b="$b" -v c="$c" -v r1="$rss_one" -v r30="$rss_all" \
  -v mode="$adaptive" 'BEGIN {
  printf "30 lanes (10 Memsense recordings x 3 axes, 13,000 rows each), adaptive %s\n", mode
  printf "  the recordings alone on 1 thread, summed:     %6.2f s (half: %.2f s)\n", s, s / 2
  printf "  the 30-lane pipeline on 1 thread:             %6.2f s, %.2f s of CPU (half: %.2f s)\n", a, c, c / 2
  printf "  the 30-lane pipeline on 2 threads:            %6.2f s = %.3f x the half-sum, %.3f x half the CPU (target <= 1.1)\n", b, b / (s / 2), b / (c / 2)
  printf "  peak memory: 3 lanes %.1f MB, 30 lanes %.1f MB: %.2f MB per lane\n", r1, r30, (r30 - r1) / 27
}'
