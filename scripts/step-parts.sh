#!/usr/bin/env bash
# Where the step's time goes on the real lanes, and what that leaves for a step at m = 5 within
# 1.5x of m = 2: driftflow_bench's BM_RealStep (a whole step, search auto) and BM_RealSearch (its
# search alone on the same lane: the push and the query of the l nearest), TURNS runs of 3
# repetitions each. Per lane: the medians over the runs of the step, the search and the rest
# (the step less the search: the filter, the rule, the stores), each difference taken within one
# run. Then, per run, the m = 5 lanes' mean over the m = 2 lanes' mean of each part, as a median
# and range of the runs; and the search at m = 5 that a 1.5x step would leave:
# 1.5 (S2 + R2) - R5, S the search and R the rest, 2 and 5 the dimension.
#
#   bash scripts/step-parts.sh [TURNS=5] [LANES='.*']
#
# LANES, a regular expression on recording/column (adis16405_imu1/gx_dps), picks the lanes.
# The real lanes: the shipped MPU-6050 file, and the ADIS16405 and Memsense recordings of the
# shared data set when it is there (driftflow_bench says which it skips). What it cannot show:
# the rest is a difference of two timings, each with the clock's noise; it holds what does not
# depend on m too (the Compensator's push, the stages' dispatch, the normaliser); the search
# timed alone runs with its caches and branch history warm, as it is not between the filter's
# steps, so the rest may be overstated; BM_RealSearch's model is fed the lane's outputs computed
# before timing, so its library is the step's up to the rounding of normalising them again.
# DRIFTFLOW_BENCH_MIN_TIME (seconds) shortens each benchmark. One side only: the turns helper
# is used for its flags, nothing alternates.
set -euo pipefail
cd "$(dirname "$0")/.."
turns=${1:-5}
lanes=${2:-.*}
bench=${DRIFTFLOW_BENCH:-build/apps/bench/driftflow_bench}
[ -x "$bench" ] || bash scripts/build.sh --target driftflow_bench >/dev/null
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# shellcheck source=scripts/bench-turns.sh
source scripts/bench-turns.sh
bench_side() {
  shift
  "$bench" "$@"
}
bench_turns "$turns" "$work" "BM_Real(Step|Search)/($lanes)/search:4" run
python3 - "$work" "$turns" <<'PY'
import json, re, statistics, sys

work, turns = sys.argv[1], int(sys.argv[2])
lanes = {}  # lane -> {"m", "tau", "Step": {run: us}, "Search": {run: us}}
for t in range(turns):
    for b in json.load(open(f"{work}/run.{t}.json"))["benchmarks"]:
        if b.get("aggregate_name") != "median":
            continue
        kind, lane = re.match(r"BM_Real(Step|Search)/(.*)/search:4", b["run_name"]).groups()
        tau, m = re.search(r"tau (\d+) m (\d+)", b["label"]).groups()
        rec = lanes.setdefault(lane, {"m": int(m), "tau": int(tau), "Step": {}, "Search": {}})
        rec[kind][t] = b["real_time"]  # microseconds (the benchmarks' unit)
# Only lanes with both timings in every run: a benchmark that stopped with an error (its
# message is on driftflow_bench's stderr) has no median, and its lane is left out, said so.
for lane in [k for k, r in lanes.items()
             if any(t not in r["Step"] or t not in r["Search"] for t in range(turns))]:
    print(f"{lane}: left out, not both timed in every run")
    del lanes[lane]


def med(xs):
    return f"{statistics.median(xs):.3f}"


print("| lane | tau, m | step | search | the rest (step - search) |")
print("|---|---|---|---|---|")
for lane, r in lanes.items():
    rest = [r["Step"][t] - r["Search"][t] for t in range(turns)]
    print(f"| {lane} | {r['tau']}, {r['m']} | {med(r['Step'].values())} us | "
          f"{med(r['Search'].values())} us | {med(rest)} us |")

by_m = {2: [], 5: []}
for lane, r in lanes.items():
    if r["m"] in by_m:
        by_m[r["m"]].append(r)
if not by_m[2] or not by_m[5]:
    print("\nno lane at m = 2 or none at m = 5 among those run: no ratio")
    sys.exit(0)
ratios = {"step": [], "search": [], "rest": []}
room = []
for t in range(turns):
    mean = {}
    for m, rs in by_m.items():
        step = statistics.mean(r["Step"][t] for r in rs)
        search = statistics.mean(r["Search"][t] for r in rs)
        mean[m] = (step, search, step - search)
    for i, part in enumerate(ratios):
        ratios[part].append(mean[5][i] / mean[2][i])
    room.append((1.5 * mean[2][0] - mean[5][2], mean[5][1]))
print(f"\nm = 5 over m = 2 (lanes: {len(by_m[5])} at m = 5, {len(by_m[2])} at m = 2; the median "
      f"and range of {turns} runs):\n")
for part, rs in ratios.items():
    print(f"- {part}: {statistics.median(rs):.2f}x ({min(rs):.2f}-{max(rs):.2f})")
print(f"- a step at m = 5 within 1.5x of m = 2 leaves its search "
      f"{med([a for a, _ in room])} us; it takes {med([b for _, b in room])} us")
PY
