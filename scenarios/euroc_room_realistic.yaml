# euroc_room (EuRoC V1-like Lissajous flight in a 6 x 6 x 3 m room, EuRoC cam0 model, ADIS16448
# at 200 Hz) with the errors of a real IMU and a real calibration (issue 12; docs/sim.md,
# "Realistic IMU and calibration errors"). cam0 only: the monocular estimator reads cam0.
#   - biases of the real V1_01 IMU: b_a = (-0.02, 0.14, 0.09) m/s^2, b_w = (-0.002, 0.021, 0.078) rad/s,
#     random walk and white noise at the ADIS16448 datasheet values (the imu defaults);
#   - vibration 0.11 m/s^2 and 0.005 rad/s RMS per axis in a 60-240 Hz band: a rotor line at
#     113 +- 3 Hz (7 s drift period) and its 2nd harmonic carry half the variance, band-pass noise
#     the other half. Sampled at 200 Hz without an anti-alias filter the lines land at 87 +- 3 Hz
#     and 26 +- 6 Hz, near the peaks of the real V1_01 accelerometer (27 Hz, 92-98 Hz);
#   - IMU scale 0.3 % and misalignment ~0.1 deg (L_a lower triangular, L_w full; thesis 3.8-3.9);
#   - camera-IMU time offset -3 ms (t_imu = t_cam + offset), which sensor.yaml does not know
#     (nominal 0), and a 0.5 deg / 1 cm error between the nominal T_BS in sensor.yaml and the
#     true one (axis and direction drawn from the seed); the truth is in mav0/cam0/sensor_truth.yaml.
name: euroc_room_realistic
duration_s: 60.0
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
  initial_gyro_bias: [-0.002, 0.021, 0.078]
  initial_acc_bias: [-0.02, 0.14, 0.09]
  # 1 + 0.003 scale on the diagonal, 0.1 deg = 1.745e-3 rad of misalignment off it.
  L_a: [[1.003, 0.0, 0.0], [0.001745, 0.997, 0.0], [-0.001745, 0.001745, 1.002]]
  L_w: [[0.997, 0.001745, -0.001745], [-0.001745, 1.003, 0.001745], [0.001745, -0.001745, 1.002]]
  vibration:
    acc_rms: [0.11, 0.11, 0.11]
    gyro_rms: [0.005, 0.005, 0.005]
    band_low_hz: 60.0
    band_high_hz: 240.0
    rotor_freq_hz: 113.0
    rotor_drift_hz: 3.0
    rotor_drift_period_s: 7.0
    harmonics: 2
    harmonic_fraction: 0.5
cameras:
  - name: cam0
    orientation: forward
    p_bc: [0.0, 0.055, 0.0]
    rate_hz: 20.0
    time_offset_s: -0.003
    render: {noise_sigma: 1.5, vignetting: 0.3}
    calibration_error:
      rotation_deg: 0.5
      translation_m: 0.01
      time_offset_s: 0.003
landmarks:
  count: 3000
