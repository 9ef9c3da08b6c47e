#!/usr/bin/env bash
# End to end: `driftflow run` on a 3-axis CSV of ROWS rows made from the MPU-6050 recording
# (pipelines/data, the same file as ../shared/data/mpu6050_tomisuarez2_static), repeated, and
# on one ten times longer: samples per second (3 lanes x rows, CSV parsing and writing
# included) and peak resident memory from GNU time. The pipeline is the paper's chain with tau
# and m given (one C-C estimate would be the same constant cost in both runs).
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
  - {type: akf, transition: paper}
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
