# Preset: the realistic-error simulator (scenarios/euroc_room_realistic.yaml, docs/sim.md): the
# simulator's rig with biases, bias walk, band-limited vibration, IMU scale/misalignment, a
# camera-IMU time offset and 0.5 deg / 1 cm extrinsic errors that its sensor.yaml does not know.
# Load with --config; keys not given keep their defaults.
dataset:
  cameras: [cam0]
  use_depth: false
  use_range: false
estimator:
  master_camera: 0
  imu:
    gravity_magnitude: 9.81
    # In-flight noise, measured with scripts/imu_noise_vs_gt.py on seed 1's dataset (preintegrated
    # deltas against the ground truth over 0.1-4 s, fitted to sigma^2(T) = sigma_w^2 T +
    # sigma_rw^2 T^3/3; docs/backend.md, "A real IMU"); sensor.yaml has the datasheet's values,
    # which the vibration makes 3-5x too small.
    acc_noise_density: 0.00602    # [m/s^2/sqrt(Hz)]
    acc_random_walk: 0.00911      # [m/s^3/sqrt(Hz)]
    gyro_noise_density: 0.000676  # [rad/s/sqrt(Hz)]
    gyro_random_walk: 0.000284    # [rad/s^2/sqrt(Hz)]
  window:
    # The gauge prior on the first published state (the initial window's newest keyframe), so the
    # published covariance is relative to the pose a first-pose alignment scores it against
    # (docs/backend.md, "The gauge is the first published state": 5 seeds, first-pose position
    # NEES 8.85 / 0.97 / 103 / 1.69 / 31.7 -> 1.55 / 0.73 / 0.72 / 1.52 / 0.73, ATE 0.0273 -> 0.0272 m).
    gauge:
      keyframe: newest
    # The nominal extrinsic is 0.5 deg / 1 cm and the time offset 3 ms off the truth: estimate
    # both online (App. E.1, E.2).
    calibration:
      estimate_extrinsics: true
      estimate_time_offset: true
      # The IMU's 0.3 % / 0.1 deg scale and misalignment stay unestimated (imu_intrinsics: none):
      # 'full' makes the extrinsic rotation consistent (6 sigma -> < 1 sigma) but costs 6 % ATE and
      # leaves rotation and tilt NEES below their bounds (docs/backend.md, "IMU intrinsics").
  failure:
    max_rotation_jump_deg: 50.0
    max_acc_bias: 2.5
    max_gyro_bias: 1.0
