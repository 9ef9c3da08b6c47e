#!/usr/bin/env bash
# driftflow.dask.run on a LocalCluster of 1 and then 2 worker processes (one thread each, one
# oneTBB thread per task) over a fleet of FILES recordings of ROWS rows each, made from the
# shipped MPU-6050 recording (each file rotated by a different offset, so no two are alike),
# and `driftflow run` on the same pipeline for reference. Prints each run's seconds, REPEAT
# times; quote medians. The cluster's start is not timed.
#
#   bash scripts/dask-scaling.sh [FILES=8] [ROWS=100000] [REPEAT=3]
set -euo pipefail
cd "$(dirname "$0")/.."
files=${1:-8}
rows=${2:-100000}
repeat=${3:-3}
build=${DRIFTFLOW_BUILD:-build}
case $build in /*) ;; *) build=$PWD/$build ;; esac
[ -f "$build/python/driftflow/__init__.py" ] || bash scripts/build.sh >/dev/null
python=/usr/bin/python3
if ! "$python" -c 'import distributed, numpy' 2>/dev/null; then
  echo "SKIPPED: dask-scaling needs python3-distributed (scripts/install-deps.sh installs it)"
  exit 0
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
PYTHONPATH="$build/python" DRIFTFLOW_CLI="$build/driftflow" "$python" scripts/dask_scaling.py \
  "$files" "$rows" "$repeat" "$work"
