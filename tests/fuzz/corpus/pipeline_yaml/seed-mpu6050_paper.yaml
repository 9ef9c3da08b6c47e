# The paper's experiment on the shipped MPU-6050 recording (the paper's chip, static, 100 Hz):
# the first 5000 samples of each axis are the prior window, the rest is compensated, and the
# standard deviation after is compared with the raw one (and with the paper's AR(1) baseline).
# Clipping the stream (apply: stream) is the paper's setting; it caps real rotation, so it is
# only for reproduction.
#
#   driftflow run pipelines/mpu6050_paper.yaml       # writes pipelines/out/mpu6050-paper/
pipeline: mpu6050-paper
prior: 5000
sources:
  - type: file
    device: mpu0
    path: data/mpu6050_static_test.csv
    time: t_s
    columns: [gx_lsb, gy_lsb, gz_lsb]
    scale: 131                     # 131 LSB per deg/s: the lanes work in deg/s
stages:
  - {type: outlier_clip, k_sigma: 3, apply: stream}
  - {type: normalise}
  - {type: cc_estimate, t_max: 200}
  - {type: neighbours, n_max: 5000, l: auto}
  - {type: akf, transition: paper, adaptive: none}
sinks:
  - {type: csv, path: "out/{pipeline}/{device}.csv"}
  - {type: report, path: "out/{pipeline}"}
