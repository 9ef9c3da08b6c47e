#!/usr/bin/env bash
# `driftflow allan` beside a vectorised numpy implementation of the same estimators
# (scripts/allan_numpy.py) on one file: by default a 4-hour log at 400 Hz, 3 axes (5.76 M rows),
# made from the shipped MPU-6050 recording's rows repeated with fresh white noise added (so no
# two hours are alike). Prints each side's seconds (driftflow's include reading the CSV; numpy's
# reading and its estimators apart) and peak resident memory, REPEAT times each; quote medians.
# Needs python3-numpy and GNU time.
#
#   bash scripts/allan-bench.sh [ROWS=5760000] [REPEAT=3]
set -euo pipefail
cd "$(dirname "$0")/.."
rows=${1:-5760000}
repeat=${2:-3}
tool=${DRIFTFLOW_TOOL:-build/driftflow}
[ -x "$tool" ] || bash scripts/build.sh --target driftflow_cli >/dev/null
python=/usr/bin/python3
"$python" -c 'import numpy' 2>/dev/null || python=python3
if ! "$python" -c 'import numpy' 2>/dev/null; then
  echo "SKIPPED: allan-bench needs python3-numpy (scripts/install-deps.sh installs it)"
  exit 0
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$python" - "$rows" "$work/log.csv" <<'PY'
import sys
import numpy as np
rows, out = int(sys.argv[1]), sys.argv[2]
base = np.loadtxt("pipelines/data/mpu6050_static_test.csv", delimiter=",", skiprows=1,
                  usecols=(1, 2, 3)) / 131
rng = np.random.default_rng(1)
y = base[np.arange(rows) % len(base)] + rng.normal(0, 0.02, (rows, 3))
t = np.arange(rows) / 400
np.savetxt(out, np.column_stack((t, y)), delimiter=",", fmt=["%.4f", "%.6f", "%.6f", "%.6f"],
           header="t_s,gx_dps,gy_dps,gz_dps", comments="")
PY
echo "allan-bench: $rows rows x 3 columns at 400 Hz ($(du -h "$work/log.csv" | cut -f1))"
for _ in $(seq "$repeat"); do
  /usr/bin/time -f "driftflow allan: %e s, peak %M KB" "$tool" allan "$work/log.csv" --quiet \
    --json "$work/a.json"
  /usr/bin/time -f "numpy (total): %e s, peak %M KB" "$python" scripts/allan_numpy.py \
    "$work/log.csv" gx_dps,gy_dps,gz_dps
done
"$python" - "$work/a.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
for c, o in j.items():
    print(f"  driftflow {c}: m {o['m'][-1]}: adev {o['adev'][-1]:.6g} mdev {o['mdev'][-1]:.6g} hdev {o['hdev'][-1]:.6g}")
PY
