# The useful camera changes during the flight (thesis 6.4.1, Fig. 6.6; issue 15): an 8 m x 8 m x 4 m
# textured room, forward + downward cameras (synchronized, 20 Hz). First part (0-11.25 s): two fast
# passes (~1.2 m/s) 0.6 m above the floor, weaving +-0.3 m, with the heading held at +x: the
# downward camera's floor features leave its view within a second while the forward camera sees
# the far walls for seconds. Second part (from 14.25 s): 2.8 m up, slow drift with yaw swings of
# +-1 rad every 2 s: the forward camera's features leave its view fast while the downward camera
# sees the floor turning about its axis.
name: altitude_yaw_change
duration_s: 24.0
seed: 11
scene:
  type: room
  size: [8.0, 8.0, 4.0]
  center: [0.0, 0.0, 2.0]
trajectory:
  type: waypoints
  # t, x, y, z, yaw, stop
  waypoints: [ 0.0,  -3.0,   -2.0, 0.6,  0.0, 1,
               1.5,  -2.083, -1.7, 0.7,  0.0, 0,
               2.25, -1.167, -2.3, 0.5,  0.0, 0,
               3.0,  -0.25,  -1.7, 0.7,  0.0, 0,
               3.75,  0.667, -2.3, 0.5,  0.0, 0,
               4.5,   1.583, -1.7, 0.7,  0.0, 0,
               5.25,  2.5,   -2.0, 0.6,  0.0, 0,
               6.75,  2.5,   -0.5, 0.6,  0.0, 0,
               7.5,   1.667, -0.2, 0.7,  0.0, 0,
               8.25,  0.833, -0.8, 0.5,  0.0, 0,
               9.0,   0.0,   -0.2, 0.7,  0.0, 0,
               9.75, -0.833, -0.8, 0.5,  0.0, 0,
              10.5,  -1.667, -0.2, 0.7,  0.0, 0,
              11.25, -2.5,   -0.5, 0.6,  0.0, 0,
              14.25, -0.5,    0.0, 2.8,  0.0, 0,
              16.25, -0.1,    0.2, 2.8,  1.0, 0,
              18.25, -0.5,    0.0, 2.8, -1.0, 0,
              20.25, -0.1,   -0.2, 2.8,  1.0, 0,
              22.25, -0.5,    0.0, 2.8, -1.0, 0,
              24.0,  -0.3,    0.0, 2.8,  0.0, 1]
  yaw_mode: fixed
  tilt: true
cameras:
  - {name: cam0, orientation: forward, p_bc: [0.1, 0.0, 0.0], rate_hz: 20.0}
  - {name: cam1, orientation: down, p_bc: [0.0, 0.0, -0.05], rate_hz: 20.0}
