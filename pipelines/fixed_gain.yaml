# An adaptive rule from a plugin: fixed_gain.constant (plugins/fixed_gain) replaces the Kalman
# gain of the paper's filter by a fixed one, K = gain I, on the shipped MPU-6050 recording. Any
# rule a plugin registers is chosen the same way, by name after `adaptive:`, and its own
# parameters (here `gain`) are written on the akf stage beside it.
#
#   driftflow run pipelines/fixed_gain.yaml       # writes pipelines/out/fixed-gain/
#
# `libfixed_gain.so` is found in DRIFTFLOW_PLUGIN_PATH, then in the install's plugin folder
# (where driftflow's build and `cmake --install` put it).
pipeline: fixed-gain
prior: 5000
plugins: [libfixed_gain.so]
sources:
  - type: file
    device: mpu0
    path: data/mpu6050_static_test.csv
    time: t_s
    columns: [gx_lsb, gy_lsb, gz_lsb]
    scale: 131
stages:
  - {type: outlier_clip, k_sigma: 3}
  - {type: normalise}
  - {type: cc_estimate, t_max: 200}
  - {type: neighbours, n_max: 5000}
  - {type: akf, transition: paper, adaptive: fixed_gain.constant, gain: 0.3}
sinks:
  - {type: csv, path: "out/{pipeline}/{device}.csv"}
  - {type: report, path: "out/{pipeline}"}
