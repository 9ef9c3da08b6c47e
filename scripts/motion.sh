#!/usr/bin/env bash
# The motion evaluation of docs/MOTION.md: known motion on real resting noise (the shipped
# MPU-6050 recording, and the ADIS16405 one when the shared data set is beside the checkout),
# and the real moving recordings (the shipped x-io NGIMU walk and x-io Fusion example; EuRoC
# MH_01 from the shared data set). Tables go to standard output, plots to docs/motion/, every
# figure as JSON to out/motion/.
#
#   bash scripts/motion.sh
set -euo pipefail
cd "$(dirname "$0")/.."
tool=build/driftflow
[ -x "$tool" ] || bash scripts/build.sh --target driftflow_cli >/dev/null
out=docs/motion
json=out/motion
mkdir -p "$out" "$json"
shared=${DRIFTFLOW_SHARED:-../shared}

echo "## Known motion on the MPU-6050's resting noise (gx, shipped)"
"$tool" motion pipelines/data/mpu6050_static_test.csv --column gx_lsb --scale 131 \
  --plot "$out/turn-mpu6050.svg" --json "$json/mpu6050.json"
echo
echo "## The trade-off of min_rate on the MPU-6050's resting noise (gx, shipped)"
"$tool" motion pipelines/data/mpu6050_static_test.csv --column gx_lsb --scale 131 --n-min 2000 \
  --sweep-min-rate 0.25,0.5,1,2 --plot "$out/min-rate-mpu6050.svg" --json "$json/min-rate.json"
adis="$shared/data/adis16405_smac_imudata/adis16405_imu1_static_first320000.csv"
if [ -f "$adis" ]; then
  echo
  echo "## Known motion on the ADIS16405's resting noise (imu1 gx, shared data set)"
  head -n 40001 "$adis" >"$json/adis16405_imu1_first40000.csv"
  "$tool" motion "$json/adis16405_imu1_first40000.csv" --column gx_dps --json "$json/adis16405.json"
fi
memsense="$shared/data/memsense_ansfl_rapidgyrocal/memsense_test_rec00.csv"
if [ -f "$memsense" ]; then
  echo
  echo "## Known motion on the Memsense MS-IMU3025's resting noise (rec00 ch0, 250 Hz, shared)"
  "$tool" motion "$memsense" --column ch0_dps --json "$json/memsense.json"
fi

for c in gx_dps gy_dps gz_dps; do
  echo
  echo "## Real motion: x-io NGIMU foot-mounted walk, $c (400 Hz, prior 2.5 s)"
  plot=()
  if [ "$c" = gy_dps ]; then plot=(--plot "$out/ngimu-gy.svg"); fi
  "$tool" motion pipelines/data/ngimu_short_walk_gyro.csv --column "$c" --moving --n-min 1000 \
    --t-max 100 --json "$json/ngimu-$c.json" "${plot[@]}"
done
for c in gx_dps gy_dps gz_dps; do
  echo
  echo "## Real motion: x-io Fusion example, $c (99 Hz, prior 10 s)"
  "$tool" motion pipelines/data/fusion_sensor_data_gyro.csv --column "$c" --moving --n-min 1000 \
    --t-max 100 --json "$json/fusion-$c.json"
done
euroc="$shared/data/euroc_mh01_adis16448/euroc_mh01_imu0_gyro.csv"
if [ -f "$euroc" ]; then
  for c in gx_rads gy_rads gz_rads; do
    echo
    echo "## Real motion: EuRoC MH_01 ADIS16448, $c (200 Hz, prior the still part from 22 s)"
    "$tool" motion "$euroc" --column "$c" --scale 0.017453292519943295 --moving --start 22 \
      --n-min 1800 --t-max 100 --json "$json/euroc-$c.json"
  done
fi
