# Preset: EuRoC / ASL MAV datasets with both cameras, cam0 + cam1 hardware-synchronized (thesis
# 5.1.1, docs/multicamera.md): cam0 is the master camera whose keyframes drive the window; at each
# keyframe cam0's features are matched into cam1's frame of the same stamp (KLT left->right with an
# epipolar check), so every matched landmark has its depth from the baseline at once (scale
# observable at rest; initialization at rest), and cam1's own tracks add their trails. One trail
# budget split evenly (5.3.3). Load
# with --config; keys not given keep their defaults (msvio config --dump --config
# config/euroc_stereo.yaml). The IMU noise: as config/euroc_mono.yaml (in-flight values).
dataset:
  cameras: [cam0, cam1]
  use_depth: false
  use_range: false
estimator:
  master_camera: 0
  imu:
    acc_noise_density: 0.0151   # [m/s^2/sqrt(Hz)]  sensor.yaml: 0.002
    acc_random_walk: 0.0243     # [m/s^3/sqrt(Hz)]  sensor.yaml: 0.003
    gyro_noise_density: 0.000954  # [rad/s/sqrt(Hz)]  sensor.yaml: 0.00016968
    gyro_random_walk: 0.00069   # [rad/s^2/sqrt(Hz)]  sensor.yaml: 1.9393e-05
  window:
    # The gauge's position sigma 1 mm, as config/euroc_mono.yaml (why there): hybrid flight
    # position NEES 0.63 -> 1.78 / 3, ATE 0.0068 -> 0.0068 m.
    gauge:
      sigma_position: 0.001
    selection:
      strategy: even_split
    # Only solved trails enter the prior (the default): with the stereo matching it measured
    # 0.0067 m vs 0.0079 m (every trail) on the hybrid real-IMU flight; without the matching two
    # cameras preferred every trail (0.0147 vs 0.0169 m; docs/multicamera.md).
    marginalize_only_solved_trails: true
  multicamera:
    mode: synchronized
    # Left->right matching (docs/multicamera.md, "Stereo matching"): on the real-IMU hybrid flight
    # 0.0147 -> 0.0067 m (4-DOF), sim3 scale 1.0055 -> 1.0003, initialized at rest.
    stereo:
      enabled: true
  # Rest without a rangefinder (docs/aux.md, "Rest without a rangefinder"): the final stream
  # (trajectory_imu.tum, odometry.csv) from the first IMU sample, a held pose while the IMU is
  # still (thresholds from the in-flight noise above), the primary once it tracks and moves.
  aux:
    rest:
      enabled: true
