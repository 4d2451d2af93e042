# Thesis 6.3 room-circle: 4 m x 4 m x 2 m room (floor, ceiling, four walls); counter-clockwise
# circle of radius 0.5 m at 1 m height with velocity-aligned heading; forward + downward cameras.
name: room_circle
duration_s: 12.0
seed: 4
scene:
  type: room
  size: [4.0, 4.0, 2.0]
  center: [0.0, 0.0, 1.0]
trajectory:
  type: circle
  center: [0.0, 0.0, 1.0]
  radius: 0.5
  speed: 0.5
  velocity_aligned_yaw: true
cameras:
  - {name: cam0, orientation: forward, p_bc: [0.1, 0.0, 0.0], rate_hz: 20.0}
  - {name: cam1, orientation: down, p_bc: [0.0, 0.0, -0.05], rate_hz: 20.0}
