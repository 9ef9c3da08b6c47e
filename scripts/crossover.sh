#!/usr/bin/env bash
# Where `search: auto` should hand over from the scan to the KD-tree, on this CPU: the step of
# the scan over the step of the KD-tree (driftflow_bench BM_AkfPsr, search:3 / search:0: the
# synthetic series in the paper's filter, tau = 2) at m = 2..5 and growing n_max, for each scan
# kernel this CPU runs (DRIFTFLOW_SIMD=avx512, then avx2). Each ratio is taken within one run of
# the benchmark, so that a change of the clock between runs cancels; the table gives the median
# of TURNS runs per kernel (run in alternating order) and their range, and the n_max at which the
# ratio, interpolated linearly, reaches 1, rounded down to a multiple of 5,000: the rule of
# choose_search() (docs/PERFORMANCE.md, "Which search").
#
#   bash scripts/crossover.sh [TURNS=2] [N_MAX...=10000 20000 50000 100000]
#
# n_max 100,000 is registered for m = 4 and 5 only. DRIFTFLOW_BENCH_MIN_TIME (seconds) shortens
# each benchmark, for a quick check that the script runs (the suite's: not a measurement).
set -euo pipefail
cd "$(dirname "$0")/.."
turns=${1:-2}
shift || true
sizes=("$@")
[ ${#sizes[@]} -gt 0 ] || sizes=(10000 20000 50000 100000)
bench=${DRIFTFLOW_BENCH:-build/apps/bench/driftflow_bench}
[ -x "$bench" ] || bash scripts/build.sh --target driftflow_bench >/dev/null
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
filter="BM_AkfPsr/m:[2-5]/n_max:($(IFS='|'; echo "${sizes[*]}"))/search:[03]\$"
# shellcheck source=scripts/bench-turns.sh
source scripts/bench-turns.sh
bench_side() {
  local simd=$1
  shift
  DRIFTFLOW_SIMD=$simd "$bench" "$@"
}
bench_turns "$turns" "$work" "$filter" avx512 avx2
python3 - "$work" "$turns" <<'EOF'
import glob, json, statistics, sys

work, turns = sys.argv[1], int(sys.argv[2])
print("| kernel | m | scan / KD-tree by n_max: median (range of the runs) | scan while n_max <= |")
print("|---|---|---|---|")
for simd in ("avx512", "avx2"):
    ratios = {}  # (m, n_max) -> one ratio per run
    for t in range(turns):
        doc = json.load(open(f"{work}/{simd}.{t}.json"))
        if doc["context"].get("scan_kernel") != simd:
            break  # this CPU does not run the kernel: the cap gave a narrower one
        med = {b["run_name"]: b["real_time"] for b in doc["benchmarks"]
               if b.get("aggregate_name") == "median"}
        for name, kd in med.items():
            if not name.endswith("/search:0"):
                continue
            scan = med.get(name[:-1] + "3")
            if scan is None:
                continue
            parts = dict(p.split(":") for p in name.split("/")[1:])
            ratios.setdefault((int(parts["m"]), int(parts["n_max"])), []).append(scan / kd)
    if not ratios:
        print(f"| {simd} | | not run by this CPU | |")
        continue
    for m in (2, 3, 4, 5):
        points = sorted((n, statistics.median(r), min(r), max(r))
                        for (mm, n), r in ratios.items() if mm == m)
        if not points:
            continue
        cells = ", ".join(f"{n:,}: {r:.2f} ({lo:.2f}-{hi:.2f})" for n, r, lo, hi in points)
        rule = f"> {points[-1][0]:,} (the scan is faster at every n_max measured)"
        if points and points[0][1] >= 1:
            rule = f"< {points[0][0]:,}"
        else:
            for (n0, r0, _, _), (n1, r1, _, _) in zip(points, points[1:]):
                if r1 >= 1:
                    cross = n0 + (n1 - n0) * (1 - r0) / (r1 - r0)
                    rule = f"{int(cross // 5000 * 5000):,} (1 at {cross:,.0f})"
                    break
        print(f"| {simd} | {m} | {cells} | {rule} |")
EOF
