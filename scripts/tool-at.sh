# shellcheck shell=bash
# Sourced by scripts/test-against.sh and scripts/same-outputs.sh: builds the command-line tool
# of revision REV in a worktree beside this checkout (../driftflow-REV, made once) and sets
# `old_tool` to its absolute path. Called from the top of the repository.
#
#   tool_at REV
tool_at() {
  local rev=$1 tree=../driftflow-$1 launcher=()
  [ -d "$tree" ] || git worktree add --detach "$tree" "$rev" >/dev/null
  if command -v ccache >/dev/null; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
  cmake -S "$tree" -B "$tree/build" -G Ninja -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" >/dev/null
  cmake --build "$tree/build" -j "$(nproc)" --target driftflow_cli >/dev/null
  # shellcheck disable=SC2034 # read by the script that sources this one
  old_tool=$(cd "$tree/build" && pwd -P)/driftflow
}
