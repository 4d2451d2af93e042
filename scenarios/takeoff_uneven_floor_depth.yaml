# takeoff_uneven_floor with a depth stream registered to the downward camera (a short-range
# depth sensor: 5 cm to 4 m, sigma = 0.002 z^2, no return at discontinuities such as the box
# edges), for the depth-aided auxiliary velocity (thesis 7.5, docs/aux.md "Depth-aided velocity
# (7.5)"): the planar flow (4.3.1) assumes the floor at the rangefinder's height under every
# feature, which the boxes break; the depth velocity measures each feature's depth. Without the
# IMU vibration of takeoff_uneven_floor (with it, both velocity sources' outputs were 3-4 cm/s
# off while hovering on seed 1, a bias not investigated here; docs/aux.md).
# The flight: takeoff_hover_land over two boxes under the forward leg (15 and 30 cm), with
# rangefinder drop-outs (0.2 s bursts at 0.5 Hz) and 3 % spurious short returns.
name: takeoff_uneven_floor_depth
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
depth:
  - {camera: 0, min_range: 0.05, max_range: 4.0, noise_coeff: 0.002, hole_fraction: 0.01}
