#!/usr/bin/env bash
# The retention of constant slow rates (0.5, 1, 2, 4 and 20 sigma for 5,000 samples) on every
# axis of every static recording: the shipped MPU-6050, and from the shared data set beside the
# checkout (when present) the ADIS16405 imu1 and imu2 (first 40,000 rows) and three Memsense
# MS-IMU3025 recordings. Extra arguments go to `driftflow motion` (the settings to judge, e.g.
# --adaptive motion). Each rate is added with both signs: the table gives the chosen settings'
# mean of the two ("kept" of `driftflow motion`'s "both signs" table), in which the resting
# noise's own mean over the segment (bias wander, which adds to one sign what it takes from the
# other and which no rule can know at the onset) cancels; then, for 1 sigma, each sign alone;
# then the mean over each recording's axes; and the false alarms per hour of the chosen
# settings on the recording's rest alone (episodes judged moving without motion added).
# docs/MOTION.md shows its output.
#
#   bash scripts/retention.sh [driftflow motion options]
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=scripts/static-recordings.sh
source scripts/static-recordings.sh
printf '%-34s %7s %7s %7s %7s %7s %8s %8s %9s\n' "recording, axis" "0.5 sd" "1 sd" "2 sd" "4 sd" \
  "20 sd" "1 sd +" "1 sd -" "alarms/h"
# One recording: its file, a label, the columns, then options for all its axes.
recording() {
  local file=$1 label=$2 columns=$3
  shift 3
  local sums="0 0 0 0 0 0 0" n=0
  for c in $columns; do
    local kept alarms
    "$tool" motion "$file" --column "$c" --scenarios retention "$@" >"$work/out" 2>/dev/null
    # The "both signs" table: "RATE sigma  kept  kept+  kept-  wander ..."; the two signs of
    # 1 sigma last.
    kept=$(awk '/^Constant rates, both signs/ { t = 1 }
                t && /^(0.5|1|2|4|20) sigma/ { v = $3; sub(/%/, "", v); printf "%s ", v }
                t && /^1 sigma/ { p = $4; m = $5; sub(/%/, "", p); sub(/%/, "", m) }
                END { printf "%s %s", p, m }' "$work/out")
    [ "$(echo "$kept" | wc -w)" = 7 ] || { echo "retention: $file $c gave no table" >&2; exit 1; }
    # "false alarms at rest (...): N episodes, M samples judged moving, in T s after the prior"
    alarms=$(awk '/^false alarms at rest/ { for (i = 1; i <= NF; i++) { if ($i == "episodes,") e = $(i - 1)
                                                                     if ($i == "in") t = $(i + 1) }
                                            printf "%.3g", 3600 * e / t }' "$work/out")
    # shellcheck disable=SC2086
    printf '%-34s %6s%% %6s%% %6s%% %6s%% %6s%% %7s%% %7s%% %9s\n' "$label, $c" $kept "${alarms:--}"
    sums=$(echo "$sums $kept" | awk '{ for (i = 1; i <= 7; i++) printf "%s ", $i + $(i + 7) }')
    n=$((n + 1))
  done
  # shellcheck disable=SC2086
  echo "$sums" | awk -v n="$n" -v l="$label, mean" \
    '{ printf "%-34s %6.1f%% %6.1f%% %6.1f%% %6.1f%% %6.1f%% %7.1f%% %7.1f%%\n", l, $1/n, $2/n, $3/n, $4/n, $5/n, $6/n, $7/n }'
}
each_static_recording 40000 "$@"
