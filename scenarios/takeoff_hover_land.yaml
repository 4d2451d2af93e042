# Takeoff from rest on a textured floor, climb to 1 m, hover, fly 1 m forward and back, land.
# Downward camera and downward rangefinder (50 Hz, 1 cm noise).
name: takeoff_hover_land
duration_s: 30.0
seed: 9
scene:
  type: outdoor
  center: [0.0, 0.0, 1.0]
  size: [4.0, 4.0, 2.0]
  backdrop_distance: 60.0
  floor: {type: mixed, texel_m: 0.002, size: 2048, feature_scale_m: 0.06}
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
