#!/usr/bin/env bash
# Installs what is needed, builds driftflow, and compensates the shipped MPU-6050 recording
# (the paper's chip, static, 100 Hz) in the paper's reproduction mode, printing the paper-style
# table. Outputs go to out/demo/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh --target driftflow_cli
./build/driftflow filter pipelines/data/mpu6050_static_test.csv \
  --columns gx_lsb,gy_lsb,gz_lsb --n-min 5000 --transition paper --adaptive none --clip-apply stream \
  --output out/demo/mpu6050_comp.csv --report out/demo/report.json --plot out/demo/mpu6050.svg
