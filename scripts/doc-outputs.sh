#!/usr/bin/env bash
# Writes into README.md and docs/*.md what their commands print, so that no document shows a
# stale output. An output block follows a marker line, either
#
#   <!-- output of: COMMAND -->               (COMMAND on the marker's line)
#   <!-- output of the command above -->      (the ```sh block just before the marker)
#
# and is the command's standard output, run from the top of the repository with the built tool
# first on PATH (so `driftflow` is build/driftflow). A command that reads ../shared is left as it
# is when the shared data set is not beside the checkout. tests/test_docs.cpp checks every block
# against what its command prints now. Needs the built tool (bash scripts/build.sh).
#
#   bash scripts/doc-outputs.sh
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/driftflow ] || { echo "doc-outputs: build the tool first (bash scripts/build.sh)" >&2; exit 1; }
export PATH="$PWD/build:$PATH"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
for doc in README.md docs/*.md; do
  grep -q '^<!-- output of' "$doc" || continue
  # The commands, one file each, in the order of their markers.
  awk -v dir="$tmp" '
    /^```sh$/ { insh = 1; cmd = ""; next }
    insh && /^```$/ { insh = 0; last = cmd; next }
    insh { line = $0; sub(/[ \t]*\\$/, "", line); sub(/^[ \t]+/, "", line)
           cmd = (cmd == "" ? line : cmd " " line); next }
    /^<!-- output of the command above/ { n++; print last > (dir "/cmd" n); close(dir "/cmd" n); next }
    /^<!-- output of: / { n++; c = $0; sub(/^<!-- output of: /, "", c); sub(/ -->$/, "", c)
                          print c > (dir "/cmd" n); close(dir "/cmd" n) }
  ' "$doc"
  n=0
  for cmd_file in $(ls "$tmp"/cmd* 2>/dev/null | sort -V); do
    n=$((n + 1))
    cmd=$(cat "$cmd_file")
    if [[ "$cmd" == *../shared/* ]] && [ ! -d ../shared ]; then
      echo "doc-outputs: $doc: left as it is (needs ../shared): $cmd"
      touch "$tmp/keep$n"
      continue
    fi
    bash -c "$cmd" 2>/dev/null >"$tmp/out$n"
    # No blank lines at the end.
    sed -i -e :a -e '/^\n*$/{$d;N;ba' -e '}' "$tmp/out$n"
  done
  # Each marker's block replaced by its output (or kept); state 1: the opening fence is next,
  # 2: inside a kept block, 3: inside a replaced one.
  awk -v dir="$tmp" '
    state == 1 && keep { print; state = 2; next }
    state == 1 { print; while ((getline l < (dir "/out" n)) > 0) print l; state = 3; next }
    state == 2 { print; if ($0 == "```") state = 0; next }
    state == 3 { if ($0 == "```") { print; state = 0 }; next }
    { print }
    /^<!-- output of/ { n++; keep = (system("test -e " dir "/keep" n) == 0); state = 1 }
  ' "$doc" >"$tmp/doc"
  cp "$tmp/doc" "$doc"
  rm -f "$tmp"/cmd* "$tmp"/out* "$tmp"/keep*
  echo "doc-outputs: $doc: $n outputs"
done
