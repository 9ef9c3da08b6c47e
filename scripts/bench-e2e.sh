#!/usr/bin/env bash
# End to end, samples per second (lanes x rows, CSV parsing and writing included) and peak
# resident memory from GNU time:
#  1. real recordings first: `driftflow filter` on every axis of the shipped MPU-6050 file and,
#     when the shared data set is beside the checkout, of the ADIS16405 imu1 and imu2 (3 x
#     320,000 rows each; at most ROWS rows of each), tau and m by the C-C method per lane, in the
#     default mode and in the paper's filter (adaptive none, stream clip: a search per sample);
#  2. synthetic length: `driftflow run` on a 3-axis CSV of ROWS rows made from the MPU-6050
#     recording (pipelines/data, the same file as ../shared/data/mpu6050_tomisuarez2_static),
#     repeated, and on one ten times longer, the paper's filter (adaptive none) with tau and m 2
#     (one C-C estimate would be the same constant cost in both runs).
#
#   bash scripts/bench-e2e.sh [ROWS=1000000]        (ROWS=20000: a few seconds)
set -euo pipefail
cd "$(dirname "$0")/.."
rows=${1:-1000000}
tool=${DRIFTFLOW_TOOL:-build/driftflow}  # the tool to time (default: the build tree's)
[ -x "$tool" ] || bash scripts/build.sh --target driftflow_cli >/dev/null
command -v /usr/bin/time >/dev/null || { echo "bench-e2e: needs GNU time (apt-get install time)" >&2; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# time_run OUT_LABEL SAMPLES TOOL ARGS...: one timed run, its line of the table
time_run() {
  local label=$1 samples=$2
  shift 2
  /usr/bin/time -v "$@" 2> "$work/time.txt" >/dev/null
  secs=$(awk -F': ' '/Elapsed \(wall clock\)/ { split($2, t, ":"); s = 0; for (i = 1; i <= length(t); i++) s = s * 60 + t[i]; print s }' "$work/time.txt")
  rss=$(awk -F': ' '/Maximum resident set size/ { print $2 / 1024 }' "$work/time.txt")
  awk -v l="$label" -v n="$samples" -v s="$secs" -v r="$rss" 'BEGIN { printf "%-44s %10d %8.2f %12.0f %10.1f\n", l, n, s, n / s, r }'
}

echo "Real recordings, tau and m by the C-C method (driftflow filter):"
printf '%-44s %10s %8s %12s %10s\n' "recording, mode" samples seconds samples/s "peak MB"
shared=${DRIFTFLOW_SHARED:-../shared}
real=("pipelines/data/mpu6050_static_test.csv|gx_lsb,gy_lsb,gz_lsb")
for imu in 1 2; do
  f=$shared/data/adis16405_smac_imudata/adis16405_imu${imu}_static_first320000.csv
  if [ -f "$f" ]; then real+=("$f|gx_dps,gy_dps,gz_dps"); else echo "  ($f not found: skipped)"; fi
done
for entry in "${real[@]}"; do
  IFS='|' read -r file columns <<<"$entry"
  head -n "$((rows + 1))" "$file" > "$work/real.csv"
  n=$(($(wc -l < "$work/real.csv") - 1))
  name=$(basename "$file" .csv)
  time_run "${name%_static*}, default" $((3 * n)) "$tool" filter "$work/real.csv" --columns "$columns" \
    --output "$work/out.csv" --quiet
  time_run "${name%_static*}, paper" $((3 * n)) "$tool" filter "$work/real.csv" --columns "$columns" \
    --adaptive none --clip-apply stream --output "$work/out.csv" --quiet
done
rm -f "$work/real.csv" "$work/out.csv"
echo
echo "Synthetic length, tau 2 and m 2 given (driftflow run):"

make_csv() {  # ROWS OUT: the recording's rows, repeated, time stamps continued
  awk -F, -v rows="$1" 'NR == 1 { next } { n++; a[n] = $2; b[n] = $3; c[n] = $4 }
    END {
      print "t_s,gx_lsb,gy_lsb,gz_lsb"
      for (i = 0; i < rows; i++) { j = i % n + 1; printf "%.2f,%s,%s,%s\n", i / 100, a[j], b[j], c[j] }
    }' pipelines/data/mpu6050_static_test.csv > "$2"
}

cat > "$work/p.yaml" <<YAML
pipeline: e2e
prior: 5000
sources: [{type: file, path: in.csv, device: mpu0, columns: [gx_lsb, gy_lsb, gz_lsb], scale: 131}]
stages:
  - {type: outlier_clip}
  - {type: normalise}
  - {type: neighbours, tau: 2, m: 2}
  - {type: akf, transition: paper, adaptive: none}
sinks: [{type: csv, path: "out.csv"}]
YAML

printf '%-10s %12s %10s %14s %14s\n' rows samples seconds samples/s "peak RSS (MB)"
for n in "$rows" $((rows * 10)); do
  make_csv "$n" "$work/in.csv"
  /usr/bin/time -v "$tool" run "$work/p.yaml" --quiet 2> "$work/time.txt"
  secs=$(awk -F': ' '/Elapsed \(wall clock\)/ { split($2, t, ":"); s = 0; for (i = 1; i <= length(t); i++) s = s * 60 + t[i]; print s }' "$work/time.txt")
  rss=$(awk -F': ' '/Maximum resident set size/ { print $2 / 1024 }' "$work/time.txt")
  awk -v n="$n" -v s="$secs" -v r="$rss" 'BEGIN { printf "%-10d %12d %10.2f %14.0f %14.1f\n", n, 3 * n, s, 3 * n / s, r }'
  rm -f "$work/in.csv" "$work/out.csv"
done
