#!/usr/bin/env bash
# Where `search: auto` should hand over from the scan to the KD-tree, on this CPU, for each scan
# kernel it runs (DRIFTFLOW_SIMD=avx512vnni, avx512, avx2: the integer pass, the float32 AVX-512
# and the AVX2 pass), at growing n_max:
#
# - the synthetic series (driftflow_bench BM_AkfPsr, search:3 / search:0: the scan's step over
#   the KD-tree's, in the paper's filter, tau = 2) at m = 2..5;
# - real lanes, when the shared data set is there (BM_RealCrossover: the search alone, with the
#   store full; the step is the search plus the same filter work for either search, so the two
#   cross where the steps do): the ADIS16405's lanes at m = 5, 2 and 3, as the C-C method
#   chooses, and the m = 5 lane with turns, slow rates and sinusoids added, which put values
#   beyond the integer pass's grid into the store (it then takes the float32 pass).
#
# Each ratio is taken within one run of the benchmark, so that a change of the clock between
# runs cancels; the tables give the median of TURNS runs per kernel (run in alternating order)
# and their range, and the n_max at which the ratio, interpolated linearly, reaches 1, rounded
# down to a multiple of 5,000: the rule of choose_search() (docs/PERFORMANCE.md, "Which search").
#
#   bash scripts/crossover.sh [TURNS=2] [N_MAX...=10000 20000 50000 100000]
#
# n_max 100,000 is registered for m = 4 and 5 only in the synthetic table. A kernel this CPU does
# not run is said so and left out. DRIFTFLOW_BENCH_MIN_TIME (seconds) shortens each benchmark,
# for a quick check that the script runs (the suite's: not a measurement).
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
sizes_re="($(IFS='|'; echo "${sizes[*]}"))"
# BM_RealCrossover runs a fixed number of iterations (the same window of samples for both
# searches), which Google Benchmark appends to its name.
filter="BM_AkfPsr/m:[2-5]/n_max:$sizes_re/search:[03]\$|BM_RealCrossover/.*/n_max:$sizes_re/search:[03]/iterations:[0-9]+\$"
# shellcheck source=scripts/bench-turns.sh
source scripts/bench-turns.sh
bench_side() {
  local simd=$1
  shift
  DRIFTFLOW_SIMD=$simd "$bench" "$@"
}
# The kernels this CPU runs: DRIFTFLOW_SIMD caps the kernel, so a kernel the CPU lacks would
# run a narrower one; it is left out (and said so below) rather than measured twice.
kernels=()
for k in avx512vnni avx512 avx2; do
  got=$(DRIFTFLOW_SIMD=$k "$bench" --benchmark_filter='^BM_Ar1Kalman$' --benchmark_min_time=0.001 \
    --benchmark_format=json | python3 -c 'import json, sys; print(json.load(sys.stdin)["context"]["scan_kernel"])')
  [ "$got" != "$k" ] || kernels+=("$k")
done
if [ ${#kernels[@]} -eq 0 ]; then
  echo "this CPU runs none of the scan's vector kernels (AVX2 and FMA at least): auto is the KD-tree"
  exit 0
fi
bench_turns "$turns" "$work" "$filter" "${kernels[@]}"
python3 - "$work" "$turns" "${kernels[@]}" <<'EOF'
import json, re, statistics, sys

work, turns, measured = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
kernels = ("avx512vnni", "avx512", "avx2")
# (kernel, series) -> {n_max: [ratio per run]}; a series is "synthetic, m = M" or a real lane.
ratios, ran, m_of = {}, {}, {}
for simd in kernels:
    ran[simd] = simd in measured
    for t in range(turns if ran[simd] else 0):
        doc = json.load(open(f"{work}/{simd}.{t}.json"))
        rows = {re.sub(r"/iterations:\d+$", "", b["run_name"]): b
                for b in doc["benchmarks"] if b.get("aggregate_name") == "median"}
        for name, kd in rows.items():
            if not name.endswith("/search:0"):
                continue
            scan = rows.get(name[:-1] + "3")
            if scan is None:
                continue
            n_max = int(re.search(r"/n_max:(\d+)", name).group(1))
            if name.startswith("BM_AkfPsr/"):
                series = "synthetic, m = " + re.search(r"/m:(\d)", name).group(1)
            else:
                series = name.split("/")[1] + " " + name.split("/")[2]
                m_of[series] = re.search(r" m (\d)", kd.get("label", "")).group(1)
            ratios.setdefault((simd, series), {}).setdefault(n_max, []).append(
                scan["real_time"] / kd["real_time"])


def crossing(points):
    if points[0][1] >= 1:
        return f"< {points[0][0]:,}"
    for (n0, r0), (n1, r1) in zip(points, points[1:]):
        if r1 >= 1:
            cross = n0 + (n1 - n0) * (1 - r0) / (r1 - r0)
            return f"{int(cross // 5000 * 5000):,} (1 at {cross:,.0f})"
    return f"> {points[-1][0]:,} (the scan is faster at every n_max measured)"


for title, real in (("The synthetic series (BM_AkfPsr): the scan's step over the KD-tree's", False),
                    ("Real lanes (BM_RealCrossover): the scan's search over the KD-tree's", True)):
    series = sorted({s for (_, s) in ratios if s.startswith("synthetic") != real})
    if not series:
        if real:
            print("\nNo real lanes: the shared data set is not beside the checkout "
                  "(or at $DRIFTFLOW_SHARED).")
        continue
    print(f"\n{title}\n")
    print("| kernel | series | scan / KD-tree by n_max: median (range of the runs) | scan while n_max <= |")
    print("|---|---|---|---|")
    for simd in kernels:
        if not ran[simd]:
            print(f"| {simd} | | not run by this CPU | |")
            continue
        for s in series:
            got = ratios.get((simd, s))
            if not got:
                continue
            points = sorted((n, statistics.median(r)) for n, r in got.items())
            cells = ", ".join(f"{n:,}: {statistics.median(got[n]):.2f} "
                              f"({min(got[n]):.2f}-{max(got[n]):.2f})" for n, _ in points)
            lane = f"{s} (m = {m_of[s]})" if real else s
            print(f"| {simd} | {lane} | {cells} | {crossing(points)} |")
EOF
