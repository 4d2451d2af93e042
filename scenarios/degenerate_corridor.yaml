# Thesis 7.6.1-style degenerate tunnel: a 40 m corridor of constant 2 m x 2.5 m cross-section whose
# textures are stripes constant along the corridor axis, so vision alone cannot observe motion along x.
name: degenerate_corridor
duration_s: 20.0
seed: 8
scene:
  type: corridor
  size: [40.0, 2.0, 2.5]
  center: [0.0, 0.0, 1.25]
  floor: {type: stripes, stripe_angle: 0.0, feature_scale_m: 0.15}
  walls: {type: stripes, stripe_angle: 0.0, feature_scale_m: 0.15}
  ceiling: {type: stripes, stripe_angle: 0.0, feature_scale_m: 0.2}
  backdrop: {type: uniform, mean: 0.05}
trajectory:
  type: waypoints
  waypoints: [0.0, -10.0, 0.0, 1.2, 0.0, 1,
              10.0,  0.0, 0.1, 1.3, 0.0, 0,
              20.0, 10.0, 0.0, 1.2, 0.0, 1]
  yaw_mode: velocity_aligned
  tilt: true
cameras:
  - {name: cam0, orientation: forward, p_bc: [0.1, 0.0, 0.0], rate_hz: 20.0}
  - {name: cam1, orientation: down, p_bc: [0.0, 0.0, -0.05], rate_hz: 20.0}
