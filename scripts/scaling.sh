#!/usr/bin/env bash
# Samples per second of `driftflow run` with 1 and with 2 threads, on LANES lanes of real data:
# the shipped MPU-6050 recording's three axes, each lane starting at a different row (so no two
# lanes are the same series), ROWS rows per lane, the paper's pipeline (clip, normalise, C-C
# estimate, neighbours, AKF-PSR). Each setting runs RUNS times; the median is reported.
#
#   bash scripts/scaling.sh [LANES=64] [ROWS=9000] [RUNS=3]
set -euo pipefail
cd "$(dirname "$0")/.."
lanes=${1:-64}
rows=${2:-9000}
runs=${3:-3}
tool=${DRIFTFLOW_TOOL:-build/driftflow}  # the suite runs it with its own build's tool
[ -x "$tool" ] || bash scripts/build.sh --target driftflow_cli >/dev/null
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# LANES columns from the recording's three axes, lane k shifted by 37 k rows (wrapping around).
awk -F, -v lanes="$lanes" -v rows="$rows" '
  NR == 1 { next }
  { n++; gx[n] = $2; gy[n] = $3; gz[n] = $4 }
  END {
    printf "t_s"; for (k = 0; k < lanes; k++) printf ",l%d", k; printf "\n"
    for (i = 0; i < rows; i++) {
      printf "%.2f", i / 100
      for (k = 0; k < lanes; k++) {
        j = (i + 37 * k) % n + 1; a = k % 3
        printf ",%s", (a == 0 ? gx[j] : (a == 1 ? gy[j] : gz[j]))
      }
      printf "\n"
    }
  }' pipelines/data/mpu6050_static_test.csv > "$work/lanes.csv"

cat > "$work/p.yaml" <<YAML
pipeline: scaling
prior: 5000
sources: [{type: file, path: lanes.csv}]
stages:
  - {type: outlier_clip}
  - {type: normalise}
  - {type: cc_estimate, t_max: 200}
  - {type: neighbours}
  - {type: akf, transition: paper, adaptive: none}   # the paper's filter: a search per sample
sinks: [{type: csv, path: "out/{device}.csv"}]
YAML

median() { sort -g | awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }'; }
samples=$((lanes * rows))
declare -A seconds
for threads in 1 2; do
  for ((r = 0; r < runs; r++)); do
    start=$(date +%s.%N)
    "$tool" run "$work/p.yaml" --threads "$threads" --quiet
    end=$(date +%s.%N)
    awk -v a="$start" -v b="$end" 'BEGIN { print b - a }'
  done > "$work/t$threads"
  seconds[$threads]=$(median < "$work/t$threads")
done
printf '%d lanes x %d rows (%d samples), median of %d runs on %s\n' "$lanes" "$rows" "$samples" "$runs" "$(nproc) cores"
for threads in 1 2; do
  awk -v t="$threads" -v s="${seconds[$threads]}" -v n="$samples" -v l="$lanes" \
    'BEGIN { printf "  %d thread(s): %.2f s, %.0f samples/s, %.1f lanes/s\n", t, s, n / s, l / s }'
done
awk -v a="${seconds[1]}" -v b="${seconds[2]}" 'BEGIN { printf "  speed-up from 1 to 2 threads: %.2fx\n", a / b }'
