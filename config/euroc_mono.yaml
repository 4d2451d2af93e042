# Preset: EuRoC / ASL MAV datasets with the left camera only. Load with --config; keys not
# given keep their defaults (msvio config --dump --config config/euroc_mono.yaml).
dataset:
  cameras: [cam0]
  use_depth: false
  use_range: false
estimator:
  imu:
    # In-flight noise of the EuRoC MAV's ADIS16448 (set here, these win over imu0/sensor.yaml's
    # static datasheet/Kalibr values, which are 4-30x smaller than the errors seen in flight):
    # measured with scripts/imu_noise_vs_gt.py, preintegrated deltas of the real V1_01 IMU against
    # its ground truth over 0.1-4 s, fitted to sigma^2(T) = sigma_w^2 T + sigma_rw^2 T^3/3
    # (docs/backend.md, "A real IMU"). Another vehicle or IMU (TUM-VI: a handheld BMI160) needs
    # its own measurement; delete these four keys to use the dataset's sensor.yaml.
    acc_noise_density: 0.0151   # [m/s^2/sqrt(Hz)]  sensor.yaml: 0.002
    acc_random_walk: 0.0243     # [m/s^3/sqrt(Hz)]  sensor.yaml: 0.003
    gyro_noise_density: 0.000954  # [rad/s/sqrt(Hz)]  sensor.yaml: 0.00016968
    gyro_random_walk: 0.00069   # [rad/s^2/sqrt(Hz)]  sensor.yaml: 1.9393e-05
  # The gauge prior on the first published state, so the published covariance is relative to the
  # pose a first-pose alignment scores it against (docs/backend.md, "The gauge is the first
  # published state": hybrid flight NEES position/yaw/rot/tilt 1.67/1.71/5.24/5.07 ->
  # 1.55/1.48/5.38/4.93, ATE 0.0254 -> 0.0258 m).
  # Its position sigma 1 mm instead of the default 1 cm: the gauge is a convention (thesis 4.2.3:
  # "the confidence of the initial position"), and a first-pose alignment scores the covariance
  # relative to that pose, so the default's (1 cm)^2 on every published position variance is
  # unearned (hybrid flight: position NEES 1.81 -> 2.16 / 3, ATE unchanged; stereo 0.63 -> 1.78).
  window:
    gauge:
      keyframe: newest
      sigma_position: 0.001
  # Online camera-IMU calibration (App. E) is off: EuRoC's Kalibr calibration is good, and on the
  # hybrid real-IMU flight (exact extrinsic) estimating the extrinsic cost 12 % ATE, the time
  # offset changed it by -1 % (docs/backend.md, "Online calibration"). For a rig you do not trust:
  # window:
  #   calibration:
  #     estimate_extrinsics: true
  #     estimate_time_offset: true
  # Rest without a rangefinder (docs/aux.md, "Rest without a rangefinder"): the final stream
  # (trajectory_imu.tum, odometry.csv) from the first IMU sample, a held pose while the IMU is
  # still (thresholds from the in-flight noise above), the primary once it tracks and moves.
  aux:
    rest:
      enabled: true
