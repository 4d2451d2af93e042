# The thesis' depth-aided rig (7.6.2, Fig. 7.7): the flight of failure_forward_down without the
# lights going out, with a depth stream registered to the forward camera cam0 (RealSense-like:
# 0.1-10 m, sigma = 0.002 z^2, 1 % holes, no return at discontinuities) besides the downward
# camera cam1 and the rangefinder: the auxiliary velocity from the forward camera's depth-aided
# 3D-2D correspondences (7.5) against the downward planar flow (4.3.1), docs/aux.md.
name: forward_depth_down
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
  - {name: cam1, orientation: down, p_bc: [0.0, 0.0, -0.05], rate_hz: 20.0}
rangefinder:
  enabled: true
  rate_hz: 50.0
  max_range: 8.0
  noise_std: 0.01
  p_br: [0.02, 0.0, -0.06]
depth:
  - {camera: 0, min_range: 0.1, max_range: 10.0, noise_coeff: 0.002, hole_fraction: 0.01}
