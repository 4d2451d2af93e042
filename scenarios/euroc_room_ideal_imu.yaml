# The ideal-IMU twin of euroc_room_realistic.yaml (issue 12's reference: "on the realistic-error
# simulator no seed worse than 1.5x the ideal-IMU figure"): the same room, Lissajous flight,
# camera and seeds, and the same initial biases, but the IMU is the estimator's own model — white
# noise and bias random walk at the ADIS16448 datasheet values, no vibration, no scale or
# misalignment — and the calibration is exact (no time offset, sensor.yaml = truth).
# scripts/eval_realistic.sh --scenario scenarios/euroc_room_ideal_imu.yaml --config config/sim_rig.yaml
name: euroc_room_ideal_imu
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
cameras:
  - name: cam0
    orientation: forward
    p_bc: [0.0, 0.055, 0.0]
    rate_hz: 20.0
    render: {noise_sigma: 1.5, vignetting: 0.3}
landmarks:
  count: 3000
