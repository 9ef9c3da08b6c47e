# shellcheck shell=bash
# Sourced by the timing scripts that compare runs of driftflow_bench (bench-ab.sh, crossover.sh,
# step-parts.sh). bench_turns TURNS WORK FILTER SIDE... runs, TURNS times, the function
# bench_side SIDE ARGS... that the caller defines (it runs the benchmark program for that side
# with ARGS), once per side, the sides' order reversed every other turn; each run is 3
# repetitions of the benchmarks FILTER selects, reported as aggregates in JSON, into
# WORK/SIDE.TURN.json. Taking a ratio within one turn lets a change of the machine's clock
# between turns mostly cancel. DRIFTFLOW_BENCH_MIN_TIME (seconds) shortens each benchmark, for
# the suite's checks that the scripts run (not a measurement).
bench_turns() {
  local turns=$1 work=$2 filter=$3
  shift 3
  local sides=("$@") order=() extra=() t i side
  [ -z "${DRIFTFLOW_BENCH_MIN_TIME:-}" ] || extra=("--benchmark_min_time=$DRIFTFLOW_BENCH_MIN_TIME")
  for ((t = 0; t < turns; ++t)); do
    order=("${sides[@]}")
    if [ $((t % 2)) -eq 1 ]; then
      order=()
      for ((i = ${#sides[@]} - 1; i >= 0; --i)); do order+=("${sides[i]}"); done
    fi
    for side in "${order[@]}"; do
      bench_side "$side" --benchmark_filter="$filter" --benchmark_repetitions=3 \
        --benchmark_report_aggregates_only=true --benchmark_format=json "${extra[@]}" \
        >"$work/$side.$t.json"
    done
  done
}
