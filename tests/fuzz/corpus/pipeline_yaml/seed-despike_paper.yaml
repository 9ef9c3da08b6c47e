# The paper's pipeline with a plugin stage in front: despike.median (plugins/despike) replaces
# isolated spikes, the glitches of a serial link, by the median of the last samples before the
# outlier clip and the normaliser are fitted. On this clean recording it changes nothing; on a
# serial stream with dropped bytes it keeps single bad samples out of the filter.
#
#   driftflow run pipelines/despike_paper.yaml
#
# `libdespike.so` is found in DRIFTFLOW_PLUGIN_PATH, then in the install's plugin folder (where
# driftflow's build and `cmake --install` put it); a path works too.
pipeline: despike-paper
prior: 5000
plugins: [libdespike.so]
sources:
  - type: file
    device: mpu0
    path: data/mpu6050_static_test.csv
    columns: [gx_lsb, gy_lsb, gz_lsb]
    time: t_s
    scale: 131
stages:
  - {type: despike.median, window: 7, threshold: 6}
  - {type: outlier_clip, k_sigma: 3, apply: stream}
  - {type: normalise}
  - {type: cc_estimate, t_max: 200}
  - {type: neighbours, n_max: 5000}
  - {type: akf, transition: paper, adaptive: none}
sinks:
  - {type: csv, path: "out/{pipeline}/{device}.csv"}
  - {type: report, path: "out/{pipeline}"}
