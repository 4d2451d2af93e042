# Thesis 5.4.1: horizontal square in a motion-capture arena, four short segments separated by
# aggressive stops (peak acceleration ~3 m/s^2, multirotor tilt), forward + downward cameras.
name: mocap_square_stops
duration_s: 20.0
seed: 5
scene:
  type: room
  size: [8.0, 8.0, 4.0]
  center: [0.0, 0.0, 2.0]
  clutter_boxes: 12
  clutter_max_size: 1.0
trajectory:
  type: square_stops
  center: [-1.5, -1.5, 1.2]
  side: 3.0
  segment_s: 2.0
  pause_s: 0.5
  laps: 2
  yaw: 0.0
  tilt: true
cameras:
  - {name: cam0, orientation: forward, p_bc: [0.1, 0.0, 0.0], rate_hz: 20.0}
  - {name: cam1, orientation: down, p_bc: [0.0, 0.0, -0.05], rate_hz: 20.0}
