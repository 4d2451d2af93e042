# Thesis 6.3 hall-ceiling: 4 m x 2 m x 2 m hallway (floor, ceiling, two walls; open ends with a far
# backdrop). The robot flies down the centreline (x axis) 40 cm below the ceiling with
# velocity-aligned heading; forward + downward cameras.
name: hall_ceiling
duration_s: 8.0
seed: 2
scene:
  type: hallway
  size: [4.0, 2.0, 2.0]
  center: [0.0, 0.0, 1.0]
  backdrop_distance: 30.0
trajectory:
  type: waypoints
  # t, x, y, z, yaw, stop
  waypoints: [0.0, -1.5, 0.0, 1.6, 0.0, 1,
              4.0,  0.0, 0.0, 1.6, 0.0, 0,
              8.0,  1.5, 0.0, 1.6, 0.0, 1]
  yaw_mode: velocity_aligned
  tilt: true
cameras:
  - {name: cam0, orientation: forward, p_bc: [0.1, 0.0, 0.0], rate_hz: 20.0}
  - {name: cam1, orientation: down, p_bc: [0.0, 0.0, -0.05], rate_hz: 20.0}
