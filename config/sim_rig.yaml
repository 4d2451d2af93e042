# Preset: the simulator's default rig (`msvio sim`, `msvio demo`, scenarios/*.yaml; docs/sim.md):
# the forward camera cam0 (EuRoC cam0 intrinsics and radial-tangential distortion, 752x480,
# 20 Hz; read from mav0/cam0/sensor.yaml) and the ADIS16448-like IMU at 200 Hz. The monocular
# estimator uses cam0 only; second cameras, depth and the rangefinder are not read.
# Load with --config; keys not given keep their defaults (msvio config --dump --config config/sim_rig.yaml).
dataset:
  cameras: [cam0]
  use_depth: false
  use_range: false
estimator:
  master_camera: 0
  # The IMU noise comes from the dataset's imu0/sensor.yaml, which the simulator writes from the
  # scenario's imu: section; a noise key set here would override it (docs/architecture.md).
  imu:
    # The simulator's gravity is exactly (0, 0, -9.81) m/s^2 (sim/trajectory.h).
    gravity_magnitude: 9.81
  # Rendered images have no rig parts in view and no rolling shutter; failure detection as in
  # thesis Table 4.2 (rotation jump 0.873 rad = 50 deg, |b_a| 2.5 m/s^2, |b_w| 1.0 rad/s).
  failure:
    max_rotation_jump_deg: 50.0
    max_acc_bias: 2.5
    max_gyro_bias: 1.0
