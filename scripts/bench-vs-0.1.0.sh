#!/usr/bin/env bash
# End to end on real recordings, this checkout's tool beside release 0.1.0's in one run:
# `driftflow filter` on every axis of the ADIS16405 imu1 and imu2 (3 x 320,000 rows each, from
# the shared data set beside the checkout, skipped when absent) and of the shipped MPU-6050
# (3 x 9,986), tau and m by the C-C method, in three modes:
#   default   each release's own default (0.1.0: adaptive motion; since then: rest_level,
#             which searches no neighbours, so this row is the default's cost, not the search's)
#   motion    --adaptive motion (searches every sample in both)
#   paper     --adaptive none --clip-apply stream (the paper's filter; searches every sample)
# For each: the median wall time of REPS runs of 0.1.0 (a2315d3, built in a worktree beside the
# checkout by scripts/tool-at.sh), of this tool with --search kdtree (0.1.0's search) and of
# this tool as it is; the speed-up against 0.1.0; and whether this tool's outputs are 0.1.0's
# bit for bit (they must be for the paper's filter; the motion rule has changed since).
#
#   bash scripts/bench-vs-0.1.0.sh [REPS=3] [ROWS]   (ROWS: the first ROWS rows of each file)
#
# DRIFTFLOW_OLD_TOOL names another tool to stand for 0.1.0's (the suite runs the script so,
# against its own tool, so that it cannot rot without building 0.1.0).
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=scripts/median.sh
source scripts/median.sh
# shellcheck source=scripts/tool-at.sh
source scripts/tool-at.sh
reps=${1:-3}
rows=${2:-}
new=${DRIFTFLOW_TOOL:-build/driftflow}
[ -x "$new" ] || bash scripts/build.sh --target driftflow_cli >/dev/null
if [ -n "${DRIFTFLOW_OLD_TOOL:-}" ]; then
  old=$DRIFTFLOW_OLD_TOOL
else
  tool_at a2315d3
  old=$old_tool
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
shared=${DRIFTFLOW_SHARED:-../shared}
files=("pipelines/data/mpu6050_static_test.csv|gx_lsb,gy_lsb,gz_lsb")
for imu in 1 2; do
  f=$shared/data/adis16405_smac_imudata/adis16405_imu${imu}_static_first320000.csv
  if [ -f "$f" ]; then
    files+=("$f|gx_dps,gy_dps,gz_dps")
  else
    echo "bench-vs-0.1.0: $f not found, skipped (the shared data set is not beside the checkout)"
  fi
done

# run TOOL ARGS...: wall seconds of one run, its output in $work/out.csv
run() {
  local t0 t1
  t0=$(date +%s.%N)
  "$@" --output "$work/out.csv" --quiet
  t1=$(date +%s.%N)
  awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.3f\n", b - a }'
}

printf '%-40s %-8s %9s %14s %9s %9s  %s\n' recording mode "0.1.0 s" "kdtree now s" "now s" speed-up \
  "outputs as 0.1.0's"
for entry in "${files[@]}"; do
  IFS='|' read -r file columns <<<"$entry"
  input=$file
  if [ -n "$rows" ]; then
    input=$work/in.csv
    head -n "$((rows + 1))" "$file" >"$input"
  fi
  for mode in default motion paper; do
    case $mode in
      default) args=() ;;
      motion) args=(--adaptive motion) ;;
      paper) args=(--adaptive none --clip-apply stream) ;;
    esac
    t_old=() t_kd=() t_new=()
    for ((r = 0; r < reps; r++)); do
      t_old+=("$(run "$old" filter "$input" --columns "$columns" "${args[@]}")")
      cp "$work/out.csv" "$work/old.csv"
      t_kd+=("$(run "$new" filter "$input" --columns "$columns" "${args[@]}" --search kdtree)")
      t_new+=("$(run "$new" filter "$input" --columns "$columns" "${args[@]}")")
    done
    if cmp -s "$work/old.csv" "$work/out.csv"; then same=identical; else same=different; fi
    a=$(median "${t_old[@]}") b=$(median "${t_kd[@]}") c=$(median "${t_new[@]}")
    awk -v f="$(basename "$file" .csv)" -v m="$mode" -v a="$a" -v b="$b" -v c="$c" -v s="$same" \
      'BEGIN { printf "%-40s %-8s %9.2f %14.2f %9.2f %8.2fx  %s\n", f, m, a, b, c, a / c, s }'
  done
done
