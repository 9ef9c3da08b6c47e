#!/usr/bin/env bash
# The retention of constant slow rates (0.5, 1, 2, 4 and 20 sigma for 5,000 samples) on every
# axis of every static recording: the shipped MPU-6050, and from the shared data set beside the
# checkout (when present) the ADIS16405 imu1 and imu2 (first 40,000 rows) and three Memsense
# MS-IMU3025 recordings. Extra arguments go to `driftflow motion` (the settings to judge, e.g.
# --adaptive motion); the table gives the chosen settings' "kept" column, then the mean over
# each recording's axes; "ideal 1 sd", a reference for the 1-sigma rate: sum(raw - prior mean)
# / sum(added), whose distance from 100% is how far the resting noise's mean over the segment
# is from the prior's (bias wander no rule can know at the onset); and the false alarms per
# hour of the chosen settings on the recording's rest alone (episodes judged moving without
# motion added). docs/MOTION.md shows its output.
#
#   bash scripts/retention.sh [driftflow motion options]
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=scripts/static-recordings.sh
source scripts/static-recordings.sh
printf '%-34s %7s %7s %7s %7s %7s %10s %9s\n' "recording, axis" "0.5 sd" "1 sd" "2 sd" "4 sd" \
  "20 sd" "ideal 1 sd" "alarms/h"
# One recording: its file, a label, the columns, then options for all its axes.
recording() {
  local file=$1 label=$2 columns=$3
  shift 3
  local sums="0 0 0 0 0 0" n=0
  for c in $columns; do
    local kept alarms
    "$tool" motion "$file" --column "$c" --scenarios retention "$@" >"$work/out" 2>/dev/null
    # "kept" and "kept ideal" are the 11th and 10th columns from the end.
    kept=$(awk '/^constant (0.5|1|2|4|20) sigma/ { v = $(NF - 10); sub(/%/, "", v); printf "%s ", v }
                /^constant 1 sigma/ { i = $(NF - 9); sub(/%/, "", i) }
                END { printf "%s", i }' "$work/out")
    [ -n "$kept" ] || { echo "retention: $file $c gave no table" >&2; exit 1; }
    # "false alarms at rest (...): N episodes, M samples judged moving, in T s after the prior"
    alarms=$(awk '/^false alarms at rest/ { for (i = 1; i <= NF; i++) { if ($i == "episodes,") e = $(i - 1)
                                                                     if ($i == "in") t = $(i + 1) }
                                            printf "%.3g", 3600 * e / t }' "$work/out")
    # shellcheck disable=SC2086
    printf '%-34s %6s%% %6s%% %6s%% %6s%% %6s%% %9s%% %9s\n' "$label, $c" $kept "${alarms:--}"
    sums=$(echo "$sums $kept" | awk '{ for (i = 1; i <= 6; i++) printf "%s ", $i + $(i + 6) }')
    n=$((n + 1))
  done
  # shellcheck disable=SC2086
  echo "$sums" | awk -v n="$n" -v l="$label, mean" \
    '{ printf "%-34s %6.1f%% %6.1f%% %6.1f%% %6.1f%% %6.1f%% %9.1f%%\n", l, $1/n, $2/n, $3/n, $4/n, $5/n, $6/n }'
}
each_static_recording 40000 "$@"
