# The white-noise twin of euroc_room_realistic.yaml (issue 12): the ideal-IMU twin
# (euroc_room_ideal_imu.yaml: the estimator's own IMU model, exact calibration, the same room,
# flight, camera, seeds and initial biases) with the white noise the realistic IMU shows in flight.
# The realistic IMU's vibration (0.11 m/s^2 / 0.005 rad/s RMS, 60-240 Hz, aliased at 200 Hz) is
# mostly noise power the IMU adds, which no estimator removes; here that power is white, exactly
# as the estimator models it, so realistic / twin isolates what the realistic errors cost beyond
# their noise power: the vibration's spectrum (rotor lines, not white), the scale/misalignment, the
# bias walk, the time offset and the extrinsic error (docs/sim.md, "The white-noise twin").
# White noise: scripts/imu_noise_vs_gt.py on realistic seed 1's IMU with its true intrinsics
# applied (docs/backend.md, "Consistency"): 5.26e-4 rad/s/sqrt(Hz), 0.0060 m/s^2/sqrt(Hz) (the
# datasheet's 1.7e-4 and 0.002 below the vibration); random walks at the datasheet values, as in
# the realistic scenario.
# scripts/eval_realistic.sh --scenario scenarios/euroc_room_white_imu.yaml --config config/sim_rig.yaml
name: euroc_room_white_imu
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
  gyro_noise_density: 5.26e-4
  acc_noise_density: 0.0060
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
