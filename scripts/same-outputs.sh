#!/usr/bin/env bash
# Outputs compared bit for bit with those of another revision's tool: by default release 0.1.0's
# (a2315d3) for the paper's filter (adaptive none: both transitions, the stream clip of the
# paper's experiment and the prior clip) and the Sage-Husa rule (both transitions), which must
# never change; or REV's for the rules given (each with both transitions and the prior clip).
# On the shipped MPU-6050 recording and, when the shared data set is beside the checkout, the
# ADIS16405 (first 40,000 rows), with tau and m estimated; with --every, on every recording of
# the shared data set, whole (minutes: the ADIS16405's 3 x 320,000 rows twice per case). The
# report's AR(1) baseline figures (report.json's ar1_* keys of each lane, those both revisions
# write) are compared too. Builds REV's tool in a worktree beside this checkout
# (../driftflow-REV, by scripts/tool-at.sh). Prints one line per case and exits 1 if any
# output differs.
#
#   bash scripts/same-outputs.sh                          # 0.1.0: none and sage_husa
#   bash scripts/same-outputs.sh dc8e275 motion rest_level   # the rules before they were classes
#   bash scripts/same-outputs.sh --every 287ab42 none sage_husa motion rest_level
set -euo pipefail
cd "$(dirname "$0")/.."
every=0
if [ "${1:-}" = --every ]; then
  every=1
  shift
fi
# shellcheck source=scripts/tool-at.sh
source scripts/tool-at.sh
rev=${1:-a2315d3}  # release 0.1.0
modes=("none paper stream" "none local_linear stream" "none paper prior" "sage_husa paper prior"
  "sage_husa local_linear prior")
if [ $# -gt 1 ]; then
  modes=()
  for a in "${@:2}"; do modes+=("$a paper prior" "$a local_linear prior"); done
fi
tool_at "$rev"
old=$old_tool
new=${DRIFTFLOW_TOOL:-build/driftflow}
[ -x "$new" ] || bash scripts/build.sh --target driftflow_cli >/dev/null
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
files=("pipelines/data/mpu6050_static_test.csv|gx_lsb,gy_lsb,gz_lsb|2000")
shared=${DRIFTFLOW_SHARED:-../shared}/data
adis=$shared/adis16405_smac_imudata/adis16405_imu1_static_first320000.csv
if [ "$every" = 1 ]; then
  # Each recording's columns are those of its header after the time; prior 5,000 samples for
  # the ADIS16405 (819.2 Hz), 2,000 for the others.
  while read -r f; do
    n_min=2000
    case $f in */adis16405_*) n_min=5000 ;; esac
    files+=("$f|$(head -n 1 "$f" | tr -d '\r' | cut -d, -f2-)|$n_min")
  done < <(find "$shared" -name '*.csv' | sort)
elif [ -f "$adis" ]; then
  head -n 40001 "$adis" >"$work/adis.csv"
  files+=("$work/adis.csv|gx_dps,gy_dps,gz_dps|5000")
fi
differ=0
for entry in "${files[@]}"; do
  IFS='|' read -r file columns n_min <<<"$entry"
  for mode in "${modes[@]}"; do
    read -r adaptive transition clip <<<"$mode"
    args=(filter "$file" --columns "$columns" --n-min "$n_min" --adaptive "$adaptive"
      --transition "$transition" --clip-apply "$clip" --quiet)
    "$old" "${args[@]}" --output "$work/old.csv" --report "$work/old.json"
    if ! "$new" "${args[@]}" --output "$work/new.csv" --report "$work/new.json" 2>"$work/err"; then
      # This tool stops at a filter's first runaway output (it diverged), where 0.1.0 wrote on
      # (outputs of 1e30, then NaN). Then the rows before it are compared, from a run that
      # reads only those (the filter is causal: the same rows, the same outputs); again if
      # another lane diverges before it.
      while grep -q ': it diverged' "$work/err"; do
        first=$(sed -n 's/.*(sample \([0-9]*\).*/\1/p' "$work/err" | head -n 1)
        if "$new" "${args[@]}" --max-rows "$first" --output "$work/new.csv" 2>"$work/err"; then
          break
        fi
      done
      if [ -s "$work/err" ]; then
        echo "this tool failed where $rev did not: $(cat "$work/err")" >&2
        exit 1
      fi
      there=$(sed -n "$((first + 2))p" "$work/old.csv")
      head -n "$((first + 1))" "$work/old.csv" >"$work/old-head.csv"
      if cmp -s "$work/old-head.csv" "$work/new.csv"; then verdict=identical; else verdict=DIFFERENT; differ=1; fi
      printf '%-24s %-10s %-12s %-6s %s\n' "$(basename "$file")" "$adaptive" "$transition" "$clip" \
        "$verdict up to row $first, where this tool stops (the filter diverged; $rev's row: $there)"
      continue
    fi
    if cmp -s "$work/old.csv" "$work/new.csv"; then verdict=identical; else verdict=DIFFERENT; differ=1; fi
    baseline=$(python3 - "$work/old.json" "$work/new.json" <<'PY'
import json, sys
# A one-file report is keyed by column, a pipeline's by lane under "lanes".
old, new = (j.get("lanes", j) for j in (json.load(open(p)) for p in sys.argv[1:]))
same = all({k: v for k, v in old[n].items() if k.startswith("ar1_") and k in new[n]} ==
           {k: v for k, v in new[n].items() if k.startswith("ar1_") and k in old[n]}
           for n in old)
print("identical" if same and old.keys() == new.keys() else "DIFFERENT")
PY
)
    [ "$baseline" = identical ] || differ=1
    printf '%-24s %-10s %-12s %-6s %s, AR(1) baseline %s\n' "$(basename "$file")" "$adaptive" \
      "$transition" "$clip" "$verdict ($(($(wc -l <"$work/new.csv") - 1)) rows)" "$baseline"
  done
done
exit "$differ"
