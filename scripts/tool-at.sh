# shellcheck shell=bash
# Sourced by scripts/test-against.sh, scripts/same-outputs.sh, scripts/bench-vs-0.1.0.sh and
# scripts/bench-ab.sh: builds a program of revision REV in a worktree beside this checkout
# (../driftflow-REV, made once). Called from the top of the repository.
#
#   tool_at REV    # the command-line tool; sets `old_tool` to its absolute path
#   bench_at REV   # driftflow_bench (Google Benchmark installed); sets `old_bench`
build_at() {
  local rev=$1 target=$2 tree=../driftflow-$1 launcher=()
  [ -d "$tree" ] || git worktree add --detach "$tree" "$rev" >/dev/null
  if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
  cmake -S "$tree" -B "$tree/build" -G Ninja -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" >/dev/null
  cmake --build "$tree/build" -j "$(nproc)" --target "$target" >/dev/null
}
tool_at() {
  build_at "$1" driftflow_cli
  # shellcheck disable=SC2034 # read by the script that sources this one
  old_tool=$(cd "../driftflow-$1/build" && pwd -P)/driftflow
}
bench_at() {
  build_at "$1" driftflow_bench
  # shellcheck disable=SC2034 # read by the script that sources this one
  old_bench=$(cd "../driftflow-$1/build" && pwd -P)/apps/bench/driftflow_bench
}
