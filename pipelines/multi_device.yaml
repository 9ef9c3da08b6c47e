# Three devices, nine lanes, one run: a static MPU-6050 (100 Hz, raw counts), a foot-mounted
# x-io NGIMU on a walk (400 Hz, deg/s) and a hand-held x-io device (99 Hz, irregular time
# stamps, deg/s). Each axis is a lane of its own; all run in parallel in one flow graph.
#
# Every device rests for its first seconds, which is the prior window here (1000 samples: 10 s,
# 2.5 s and 10 s), then two of them move. The default adaptive rule (rest_level) outputs the
# rest level at rest and lets the real rotation through with the tracked drift removed; the
# report counts, per lane, the samples it judged as motion (docs/MOTION.md).
#
#   driftflow run pipelines/multi_device.yaml --threads 2
pipeline: multi-device
prior: 1000
sources:
  - type: file
    device: mpu0
    path: data/mpu6050_static_test.csv
    columns: [gx_lsb, gy_lsb, gz_lsb]
    scale: 131
  - type: file
    device: ngimu
    path: data/ngimu_short_walk_gyro.csv
    columns: [gx_dps, gy_dps, gz_dps]
  - type: file
    device: xio
    path: data/fusion_sensor_data_gyro.csv
    columns: [gx_dps, gy_dps, gz_dps]
stages:
  - {type: outlier_clip, k_sigma: 3}
  - {type: normalise}
  - {type: cc_estimate, t_max: 100}   # a 1000-sample prior fits t_max <= 142
  - {type: neighbours}
  - {type: akf, transition: paper}
sinks:
  - {type: csv, path: "out/{pipeline}/{device}.csv"}
  - {type: report, path: "out/{pipeline}"}
