#!/usr/bin/env bash
# Writes into README.md what the demo command prints (the block after the line
# "<!-- printed by scripts/demo.sh's command; scripts/readme-outputs.sh writes it -->"), so that
# the README never shows a stale output. A test checks that the block is what the command
# prints now (tests/test_examples.cpp). Needs the built tool (bash scripts/build.sh).
#
#   bash scripts/readme-outputs.sh
set -euo pipefail
cd "$(dirname "$0")/.."
marker='<!-- printed by scripts/demo.sh'"'"'s command; scripts/readme-outputs.sh writes it -->'
grep -qF "$marker" README.md || { echo "readme-outputs: no marker in README.md" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# The demo command of scripts/demo.sh, with its outputs in a folder of our own.
./build/driftflow filter pipelines/data/mpu6050_static_test.csv \
  --columns gx_lsb,gy_lsb,gz_lsb --n-min 5000 --transition paper --adaptive none --clip-apply stream \
  --output "$tmp/mpu6050_comp.csv" --report "$tmp/report.json" --plot "$tmp/mpu6050.svg" \
  2>/dev/null >"$tmp/out.txt"
# The tables: from the first table's header to the line before the first "wrote", no blank end.
awk '/^column  raw std/ {on = 1} /^wrote / {on = 0} on' "$tmp/out.txt" |
  sed -e :a -e '/^\n*$/{$d;N;ba' -e '}' >"$tmp/block.txt"
# README.md with the fenced block after the marker replaced.
awk -v marker="$marker" -v block="$tmp/block.txt" '
  skip && /^```$/ { skip = 0; next }
  skip { next }
  { print }
  $0 == marker { getline; print "```"; while ((getline l < block) > 0) print l; print "```"; skip = 1 }
' README.md >"$tmp/README.md"
cp "$tmp/README.md" README.md
echo "readme-outputs: README.md shows what the demo command prints"
