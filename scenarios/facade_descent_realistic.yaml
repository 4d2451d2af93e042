# facade_descent (the useful camera changes mid-flight; issue 15, docs/selection.md) with the
# errors of a real IMU (as scenarios/euroc_room_realistic.yaml, docs/sim.md "Realistic IMU and
# calibration errors"): the V1_01 biases b_a = (-0.02, 0.14, 0.09) m/s^2, b_w = (-0.002, 0.021,
# 0.078) rad/s, ADIS16448 datasheet noise and random walk (the imu defaults), scale 0.3 % and
# misalignment ~0.1 deg (L_a, L_w), vibration 0.11 m/s^2 / 0.005 rad/s RMS per axis (60-240 Hz,
# rotor line 113 +- 3 Hz and its 2nd harmonic); image noise sigma 4 DN instead of 1 (both cameras).
# Built to see whether the trail budget matters more once the IMU and the images are poorer
# (issue 15): docs/selection.md, "Poorer sensors".
name: facade_descent_realistic
duration_s: 25.0
seed: 21
scene:
  type: outdoor
  size: [20.0, 20.0, 2.0]
  center: [0.0, 0.0, 1.0]
  backdrop_distance: 40.0
  extra_boxes: [4.0, -8.0, 0.0, 5.0, 8.0, 20.0]
trajectory:
  type: waypoints
  # t, x, y, z, yaw, stop
  waypoints: [ 0.0,  2.5, -3.0, 14.0, 0.0,     1,
               2.0,  2.3, -1.5, 14.4, 0.0,     0,
               3.5,  2.7,  0.0, 13.6, 0.0,     0,
               5.0,  2.3,  1.5, 14.4, 0.0,     0,
               6.5,  2.5,  3.0, 14.0, 0.0,     0,
               8.0,  2.7,  1.5, 13.6, 0.0,     0,
               9.5,  2.3,  0.0, 14.4, 0.0,     0,
              11.0,  2.5, -1.5, 14.0, 0.0,     0,
              14.5,  0.0, -2.0,  0.5, 3.14159, 0,
              16.0, -1.0, -1.0,  0.4, 3.14159, 0,
              17.5, -0.5,  0.5,  0.6, 3.14159, 0,
              19.0, -1.5,  2.0,  0.4, 3.14159, 0,
              20.5, -1.0,  3.0,  0.6, 3.14159, 0,
              22.0, -2.0,  1.5,  0.4, 3.14159, 0,
              23.5, -1.5,  0.0,  0.6, 3.14159, 0,
              25.0, -1.0, -1.5,  0.5, 3.14159, 1]
  yaw_mode: fixed
  tilt: true
imu:
  rate_hz: 200.0
  initial_gyro_bias: [-0.002, 0.021, 0.078]
  initial_acc_bias: [-0.02, 0.14, 0.09]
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
  - {name: cam0, orientation: forward, p_bc: [0.1, 0.0, 0.0], rate_hz: 20.0, render: {noise_sigma: 4.0}}
  - {name: cam1, orientation: down, p_bc: [0.0, 0.0, -0.05], rate_hz: 20.0, render: {noise_sigma: 4.0}}
