# A live MPU-6050 on a serial port, sending one line per sample: "gx,gy,gz" in raw counts at
# 100 Hz (an Arduino sketch printing the three gyro registers does this). Runs until Ctrl-C,
# which stops cleanly and writes what was computed; the output file grows as it runs. When the
# device goes away (a cable pulled), the port is reopened as soon as it is back, and the lanes'
# filters go on where they were. Each output row starts with the time it was received, t_rx_s
# (seconds since the port opened); a device that sends its own stamp names it with `time:`.
#
#   driftflow run pipelines/serial_example.yaml
#   driftflow run pipelines/serial_example.yaml --set sources[0].port=/dev/ttyACM0
pipeline: serial-example
prior: 3000                        # 30 s at rest before compensation starts
sources:
  - type: serial
    device: imu7
    port: /dev/ttyUSB0
    baud: 115200
    columns: [gx, gy, gz]
    scale: 131
    rate: 100
stages:
  - {type: outlier_clip}
  - {type: normalise}
  - {type: cc_estimate, t_max: 200}
  - {type: neighbours}
  - {type: akf}
sinks:
  - {type: csv, path: "out/{pipeline}/{device}.csv"}
  - {type: report, path: "out/{pipeline}"}
