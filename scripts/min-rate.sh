#!/usr/bin/env bash
# The trade-off of rest_level's min_rate on every static recording (scripts/static-recordings.sh):
# for min_rate = 0.25, 0.5, 1 and 2 times the prior's std, the share kept of constant rates of
# 0.5, 1 and 2 sigma, the rest std ratio, the false alarms per hour on the recording alone and
# the mixed scenario's angle error against raw's, each the mean over the recording's axes
# (`driftflow motion --sweep-min-rate`). Extra arguments go to `driftflow motion`.
# docs/MOTION.md shows its output.
#
#   bash scripts/min-rate.sh [driftflow motion options]
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=scripts/static-recordings.sh
source scripts/static-recordings.sh
factors=0.25,0.5,1,2
printf '%-28s %8s %8s %8s %8s %7s %9s %8s\n' "recording (mean of axes)" "min_rate" "0.5 sd" \
  "1 sd" "2 sd" "rest" "alarms/h" "angle"
# One recording: its file, a label, the columns, then options for all its axes.
recording() {
  local file=$1 label=$2 columns=$3
  shift 3
  local n=0
  for c in $columns; do
    "$tool" motion "$file" --column "$c" --sweep-min-rate "$factors" --json "$work/s$n.json" \
      "$@" >/dev/null
    n=$((n + 1))
  done
  python3 -c 'import json, sys
label, files = sys.argv[1], sys.argv[2:]
sweeps = [json.load(open(f))["min_rate_sweep"] for f in files]
for i, row in enumerate(sweeps[0]):
    rows = [s[i] for s in sweeps]
    mean = lambda f: sum(map(f, rows)) / len(rows)
    print("%-28s %7.3gs %7.1f%% %7.1f%% %7.1f%% %7.3g %9.3g %8.3g" % (
        label, row["factor"], *(100 * mean(lambda r, k=k: r["kept"][k]) for k in range(3)),
        mean(lambda r: r["rest_ratio"]), mean(lambda r: r["false_alarms_per_hour"]),
        mean(lambda r: r["angle_rms_over_raw"])))' "$label" "$work"/s*.json
  rm -f "$work"/s*.json
}
each_static_recording 70000 "$@"
