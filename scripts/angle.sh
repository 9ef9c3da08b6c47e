#!/usr/bin/env bash
# The integrated angle against truth on every axis of every static recording: the mixed
# scenario of `driftflow motion --scenarios mixed` (10 minutes of rest periods with turns, slow
# rates and sinusoids added to the recording's real resting noise, reused mirrored when the
# recording is shorter), on the shipped MPU-6050 and, from the shared data set beside the
# checkout (when present), the ADIS16405 imu1 and imu2 and three Memsense MS-IMU3025
# recordings. Each figure is the RMS over time of the angle error, divided by that of the raw
# rate minus the prior's mean (below 1: better than not compensating). Extra arguments go to
# `driftflow motion` (the settings to judge, e.g. --adaptive motion). docs/MOTION.md shows its
# output.
#
#   bash scripts/angle.sh [driftflow motion options]
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=scripts/static-recordings.sh
source scripts/static-recordings.sh
printf '%-34s %9s %9s %9s %11s\n' "recording, axis" "chosen" "paper" "AR(1) KF" "raw (deg)"
# One recording: its file, a label, the columns, then options for all its axes.
recording() {
  local file=$1 label=$2 columns=$3
  shift 3
  local sums="0 0 0" n=0
  for c in $columns; do
    "$tool" motion "$file" --column "$c" --scenarios mixed --json "$work/m.json" "$@" >/dev/null
    local figures
    figures=$(python3 -c 'import json, sys
m = json.load(open(sys.argv[1]))["mixed"]
print(*(format(m[k]["rms_over_raw"], ".3g") for k in ("chosen", "paper", "ar1_kf")),
      format(m["raw"]["rms_deg"], ".3g"))' "$work/m.json")
    # shellcheck disable=SC2086
    printf '%-34s %9s %9s %9s %11s\n' "$label, $c" $figures
    sums=$(echo "$sums $figures" | awk '{ for (i = 1; i <= 3; i++) printf "%s ", $i + $(i + 3) }')
    n=$((n + 1))
  done
  # shellcheck disable=SC2086
  echo "$sums" | awk -v n="$n" -v l="$label, mean" \
    '{ printf "%-34s %9.3g %9.3g %9.3g\n", l, $1/n, $2/n, $3/n }'
}
# 10 minutes after the ADIS16405's 5,000-sample prior at 100 Hz, and a little more.
each_static_recording 70000 "$@"
