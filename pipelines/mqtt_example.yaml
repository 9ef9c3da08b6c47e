# From a serial-attached MPU-6050 to MQTT and back. On the robot, each line the sensor sends
# ("gx,gy,gz" in raw counts at 100 Hz) becomes one message on imu/<robot>/gyro:
#
#   stty -F /dev/ttyUSB0 115200 raw && mosquitto_pub -h BROKER -t imu/robot1/gyro -l < /dev/ttyUSB0
#
# driftflow subscribes to every robot's topic (one device per topic: robot1, robot2, ...),
# compensates each axis, and publishes each compensated chunk to imu/<robot>/gyro/comp, rows as
# the csv sink writes them (the row as received, with its receive time t_rx_s, then gx_comp,
# gy_comp, gz_comp in counts):
#
#   driftflow run pipelines/mqtt_example.yaml
#   mosquitto_sub -h BROKER -t 'imu/+/gyro/comp'
#
# It runs until Ctrl-C. When the broker goes away, it reconnects and goes on, counting the
# reconnects and the samples lost while away in the report. For a production broker, set
# broker (host:port), tls: {ca: ...} (and cert, key when the broker asks for a client's
# certificate) and credentials (a file: user, then password) or DRIFTFLOW_MQTT_USERNAME and
# DRIFTFLOW_MQTT_PASSWORD in the environment; never a password in this file.
pipeline: mqtt-example
prior: 3000                        # 30 s at rest before compensation starts
sources:
  - type: mqtt
    broker: 127.0.0.1:1883
    topic: imu/+/gyro
    device: "{topic[1]}"           # imu/robot1/gyro -> device robot1, lanes robot1.gx ...
    columns: [gx, gy, gz]
    scale: 131                     # counts per deg/s (MPU-6050 at +-250 deg/s)
    rate: 100
    status_topic: driftflow/mqtt-example/status
stages:
  - {type: outlier_clip}
  - {type: normalise}
  - {type: cc_estimate, t_max: 200}
  - {type: neighbours}
  - {type: akf}
sinks:
  - {type: mqtt, broker: 127.0.0.1:1883, topic: "{topic}/comp"}
  - {type: report, path: "out/{pipeline}"}
