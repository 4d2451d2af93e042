# Thesis 5.4.1 / Table 5.2 with the scene chosen as the issue asks: the square with aggressive
# stops of async_square_stops.yaml flown low (0.6 m) in a 12 x 12 x 4 m hall with nearly blank
# walls and no clutter, so the forward camera alone sees far, weak structure (walls 4.5-10 m away)
# and the downward camera alone loses its features fast (a ~1.2 m footprint crossed at up to
# 1.5 m/s, 15 Hz). Forward camera 20 Hz; downward 15 Hz, trigger phase 13 ms, clock offset 4 ms.
name: async_square_low
duration_s: 20.0
seed: 5
scene:
  type: room
  size: [12.0, 12.0, 4.0]
  center: [0.0, 0.0, 2.0]
  clutter_boxes: 0
  walls: {type: low_texture}
trajectory:
  type: square_stops
  center: [-1.5, -1.5, 0.6]
  side: 3.0
  segment_s: 2.0
  pause_s: 0.5
  laps: 2
  yaw: 0.0
  tilt: true
cameras:
  - {name: cam0, orientation: forward, p_bc: [0.1, 0.0, 0.0], rate_hz: 20.0}
  - {name: cam1, orientation: down, p_bc: [0.0, 0.0, -0.05], rate_hz: 15.0, phase_s: 0.013, time_offset_s: 0.004}
