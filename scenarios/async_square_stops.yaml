# Thesis 5.4.1 / Table 5.2 with an asynchronous rig: the square with aggressive stops of
# mocap_square_stops.yaml, the downward camera at 15 Hz with a 13 ms trigger phase and a 4 ms clock
# offset against the IMU (as async_rig_forward_down.yaml), the forward camera at 20 Hz.
name: async_square_stops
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
  - {name: cam1, orientation: down, p_bc: [0.0, 0.0, -0.05], rate_hz: 15.0, phase_s: 0.013, time_offset_s: 0.004}
