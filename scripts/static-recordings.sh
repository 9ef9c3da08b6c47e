# shellcheck shell=bash
# The static recordings that scripts/retention.sh, angle.sh and min-rate.sh evaluate, sourced by
# each: the shipped MPU-6050 (prior 2,000 samples) and, from the shared data set beside the
# checkout when present, the ADIS16405 imu1 and imu2 (their first ROWS rows; prior 5,000) and
# three Memsense MS-IMU3025 recordings (prior 2,000).
#
#   each_static_recording ROWS [driftflow motion options]
#
# calls `recording FILE LABEL "COLUMNS" OPTIONS...` for each; the caller defines `recording`.
# Sourcing it, from the top of the repository, also gives the caller `$tool` (built if it is
# not there) and `$work`, a scratch folder removed at exit.
tool=${DRIFTFLOW_TOOL:-build/driftflow}
[ -x "$tool" ] || bash scripts/build.sh --target driftflow_cli >/dev/null
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
shared=${DRIFTFLOW_SHARED:-../shared}/data
each_static_recording() {
  local rows=$1
  shift
  recording pipelines/data/mpu6050_static_test.csv "MPU-6050 (shipped)" "gx_lsb gy_lsb gz_lsb" \
    --scale 131 --n-min 2000 "$@"
  for i in 1 2; do
    local adis="$shared/adis16405_smac_imudata/adis16405_imu${i}_static_first320000.csv"
    [ -f "$adis" ] || continue
    head -n "$((rows + 1))" "$adis" >"$work/adis$i.csv"
    recording "$work/adis$i.csv" "ADIS16405 imu$i" "gx_dps gy_dps gz_dps" "$@"
  done
  for r in 00 04 08; do
    local mem="$shared/memsense_ansfl_rapidgyrocal/memsense_test_rec$r.csv"
    [ -f "$mem" ] || continue
    recording "$mem" "Memsense MS-IMU3025 rec$r" "ch0_dps ch1_dps ch2_dps" --n-min 2000 "$@"
  done
}
