# takeoff_hover_land over an uneven floor, with the rangefinder's and the IMU's ground-truth
# troubles (docs/sim.md, "Depth camera and rangefinder", "Vibration"): two boxes on the floor under
# the forward leg (15 and 30 cm: the range steps onto and off them), rangefinder drop-outs (0.2 s
# bursts of no return at 0.5 Hz) and 3 % spurious short returns, rotor vibration in flight and,
# while the vehicle stands on the ground, the ground-contact vibration of the static EuRoC clip
# (0.45 / 0.6 / 0.3 m/s^2 and 0.04 / 0.02 / 0.02 rad/s RMS). tests/aux/test_aux_uneven_floor.cpp
# flies the same with the simulator's API (no images).
name: takeoff_uneven_floor
duration_s: 25.0
seed: 3
scene:
  type: outdoor
  center: [0.0, 0.0, 1.0]
  size: [4.0, 4.0, 2.0]
  backdrop_distance: 60.0
  floor: {type: mixed, texel_m: 0.002, size: 2048, feature_scale_m: 0.06}
  extra_boxes: [0.30, -0.5, 0.0, 0.50, 0.5, 0.15, 0.80, -0.5, 0.0, 1.30, 0.5, 0.30]
trajectory:
  type: takeoff_hover_land
  center: [0.0, 0.0, 0.12]   # body 12 cm above the floor when landed
  height: 1.0
  climb_s: 2.5
  hover_s: 3.0
  forward: 1.0
  tilt: true
imu:
  vibration:
    acc_rms: [0.3, 0.3, 0.3]
    gyro_rms: [0.02, 0.02, 0.02]
  ground_vibration:   # the clip's lines: ~70 Hz (accelerometer), 17-19 Hz (gyro)
    acc_rms: [0.45, 0.6, 0.3]
    gyro_rms: [0.04, 0.02, 0.02]
    band_low_hz: 10.0
    band_high_hz: 100.0
    rotor_freq_hz: 70.0
  ground_contact_z_m: 0.1201
cameras:
  - {name: cam0, orientation: down, p_bc: [0.0, 0.0, -0.05], rate_hz: 20.0}
rangefinder:
  enabled: true
  rate_hz: 50.0
  max_range: 8.0
  noise_std: 0.01
  p_br: [0.02, 0.0, -0.06]
  dropout_rate_hz: 0.5
  dropout_duration_s: 0.2
  outlier_fraction: 0.03
