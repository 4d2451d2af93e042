# The room flight of euroc_room.yaml with cam0's nominal calibration 2 deg / 3 cm / 15 ms off the
# true one (the online camera-IMU calibration test, App. E; docs/backend.md "Online calibration").
# EuRoC V1-like flight: a 6 m x 6 m x 3 m textured room with a few boxes, a stereo pair
# (EuRoC cam0 intrinsics and distortion, 11 cm baseline, 20 Hz) and the ADIS16448 IMU at 200 Hz.
# Lissajous excitation: speeds up to ~0.9 m/s, yaw +-1.2 rad, roll/pitch +-0.12 rad.
name: euroc_room_miscalibrated
duration_s: 90.0
seed: 1
scene:
  type: room
  size: [6.0, 6.0, 3.0]
  center: [0.0, 0.0, 1.5]
  clutter_boxes: 8
  clutter_max_size: 0.8
trajectory:
  type: lissajous
  center: [0.0, 0.0, 1.3]
  half_extent: [1.8, 1.8, 0.5]
  base_freq_hz: 0.08
  yaw_amplitude: 1.2
  tilt_amplitude: 0.12
imu:
  rate_hz: 200.0
  initial_gyro_bias: [-0.002, 0.021, 0.077]
  initial_acc_bias: [-0.018, 0.066, 0.031]
cameras:
  - name: cam0
    orientation: forward
    p_bc: [0.0, 0.055, 0.0]
    rate_hz: 20.0
    render: {noise_sigma: 1.5, vignetting: 0.3}
    # cam0/sensor.yaml (what the estimator is told) is 2 deg, 3 cm and 15 ms off the truth the
    # images are rendered with (cam0/sensor_truth.yaml): the online calibration test (App. E).
    calibration_error:
      rotation_deg: 2.0
      rotation_axis: [1.0, -2.0, 0.5]
      translation_m: 0.03
      translation_dir: [1.0, -1.0, 0.5]
      time_offset_s: 0.015
  - name: cam1
    orientation: forward
    p_bc: [0.0, -0.055, 0.0]
    rate_hz: 20.0
    render: {noise_sigma: 1.5, vignetting: 0.3}
landmarks:
  count: 3000
