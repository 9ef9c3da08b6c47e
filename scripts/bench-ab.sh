#!/usr/bin/env bash
# One change's speed, in alternating turns: driftflow_bench of revision REV (built in a
# worktree beside this checkout, by scripts/tool-at.sh) and of this build, run one after the
# other TURNS times (the order swapped every turn), each run 3 repetitions of the benchmarks
# FILTER selects. For each benchmark: the median of each side's medians, and the median and the
# range of the turns' ratios (this build over REV), a ratio being taken within one turn so that
# a change of the machine's clock between turns mostly cancels. Below 1: this build is faster.
#
#   bash scripts/bench-ab.sh REV [TURNS=5] [FILTER='BM_RealStep/.*/search:4']
#
# DRIFTFLOW_OLD_BENCH names REV's benchmark program instead of building it (the suite's check
# that the script runs, with this build's own); DRIFTFLOW_BENCH_MIN_TIME (seconds) shortens each
# benchmark.
set -euo pipefail
cd "$(dirname "$0")/.."
rev=${1:?usage: bench-ab.sh REV [TURNS] [FILTER]}
turns=${2:-5}
filter=${3:-BM_RealStep/.*/search:4}
bench=${DRIFTFLOW_BENCH:-build/apps/bench/driftflow_bench}
[ -x "$bench" ] || bash scripts/build.sh --target driftflow_bench >/dev/null
old_bench=${DRIFTFLOW_OLD_BENCH:-}
if [ -z "$old_bench" ]; then
  # shellcheck source=scripts/tool-at.sh
  source scripts/tool-at.sh
  bench_at "$rev"
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# shellcheck source=scripts/bench-turns.sh
source scripts/bench-turns.sh
bench_side() {
  local side=$1 program=$bench
  shift
  [ "$side" = new ] || program=$old_bench
  "$program" "$@"
}
bench_turns "$turns" "$work" "$filter" old new
python3 - "$work" "$turns" "$rev" <<'PY'
import json, statistics, sys

work, turns, rev = sys.argv[1], int(sys.argv[2]), sys.argv[3]
runs = {"old": [], "new": []}
for side in runs:
    for t in range(turns):
        doc = json.load(open(f"{work}/{side}.{t}.json"))
        runs[side].append({b["run_name"]: (b["real_time"], b["time_unit"])
                           for b in doc["benchmarks"] if b.get("aggregate_name") == "median"})
print(f"| benchmark | {rev} | this build | this / {rev}: median (range of {turns} turns) |")
print("|---|---|---|---|")
for name in runs["new"][0]:
    pairs = [(o[name][0], n[name][0]) for o, n in zip(runs["old"], runs["new"]) if name in o]
    if not pairs:
        continue
    unit = runs["new"][0][name][1]
    ratios = [n / o for o, n in pairs]
    old = statistics.median(o for o, _ in pairs)
    new = statistics.median(n for _, n in pairs)
    print(f"| {name} | {old:.3g} {unit} | {new:.3g} {unit} | {statistics.median(ratios):.3f} "
          f"({min(ratios):.3f}-{max(ratios):.3f}) |")
PY
