# Mid-air failure of the primary (thesis 4.4, issue 14): the thesis' rig — a forward camera for the
# primary VIO (cam0), a downward camera (cam1) and a downward rangefinder (50 Hz, 1 cm noise) for
# the auxiliary estimator. Takeoff from rest, a smooth loop at ~0.7 m/s about 1.15 m above the
# floor, then three stop-and-go legs up and down (a tilting multirotor's accelerometer sees horizontal
# acceleration mostly as a turned thrust; the re-initialization needs the vertical excitation),
# landing. The forward camera's lights go out for 3 s mid-air (t = 8 s to 11 s; the downward
# camera stays lit), so the primary fails (no features for failure.max_visual_outage_s), the output
# switches to the auxiliary odometry, and the primary re-initializes after the lights return.
# Run with config/sim_rig.yaml plus dataset.cameras [cam0, cam1] and dataset.use_range true
# (tests/pipeline/test_aux_failure.cpp, scripts/eval_aux_failure.py).
name: failure_forward_down
duration_s: 20.5
seed: 3
scene:
  type: room
  size: [8.0, 8.0, 3.0]
  center: [0.0, 0.0, 1.5]
  floor: {type: mixed, texel_m: 0.002, size: 2048, feature_scale_m: 0.06}
trajectory:
  type: waypoints
  # t, x, y, z, yaw, stop
  waypoints: [0.0, -1.2, -1.0, 0.12, 0.0, 1,
              1.0, -1.2, -1.0, 0.12, 0.0, 1,
              3.5, -1.0, -1.0, 1.1, 0.1, 0,
              6.0, 0.2, -1.1, 1.2, 0.3, 0,
              8.5, 1.2, 0.0, 1.1, 0.1, 0,
              11.0, 0.2, 1.0, 1.2, -0.2, 1,
              13.0, -0.8, 0.6, 1.7, -0.3, 1,
              15.0, -0.6, -0.6, 0.8, 0.0, 1,
              17.0, 0.5, -1.0, 1.5, 0.1, 1,
              19.5, 0.5, -1.0, 0.12, 0.0, 1,
              20.5, 0.5, -1.0, 0.12, 0.0, 1]
  yaw_mode: fixed
  tilt: true
cameras:
  - name: cam0
    orientation: forward
    p_bc: [0.1, 0.0, 0.0]
    rate_hz: 20.0
    render: {exposure_schedule: [8.0, 0.0, 11.0, 1.0]}
  - {name: cam1, orientation: down, p_bc: [0.0, 0.0, -0.05], rate_hz: 20.0}
rangefinder:
  enabled: true
  rate_hz: 50.0
  max_range: 8.0
  noise_std: 0.01
  p_br: [0.02, 0.0, -0.06]
