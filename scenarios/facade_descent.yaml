# The useful camera changes during the flight, outdoors (thesis 6.4.1 pattern, Fig. 6.6; 6.4.2
# flies outdoors at low altitude; issue 15): a textured ground plane, a far backdrop (40 m) and
# one building facade (a 1 m x 16 m x 20 m block, its face at x = 4 m). Forward + downward
# cameras, synchronized, 20 Hz.
# First part (0-11 s): inspecting the facade 14 m up, 1.5 m in front of it, heading held at +x
# (towards it), strafing +-3 m along it with a +-0.4 m vertical weave (~1.2 m/s): the forward
# camera sees the facade 1.1-1.9 m away; the downward camera sees the ground 14 m below (and the
# facade's lower half at a grazing angle) — as many trails, each ~90x less informative about
# the positions per observation (distance^2), with a few degrees of parallax per second.
# Descent (11-14.5 s) while turning to heading -x, away from the facade.
# Second part (from 14.5 s): low passes 0.4-0.6 m above the ground (~1.2 m/s): the downward
# camera sees the ground within a metre; the forward camera looks across the open ground at the
# backdrop ~40 m away (its lower rows see the ground from ~0.9 m out).
name: facade_descent
duration_s: 25.0
seed: 21
scene:
  type: outdoor
  size: [20.0, 20.0, 2.0]
  center: [0.0, 0.0, 1.0]
  backdrop_distance: 40.0
  extra_boxes: [4.0, -8.0, 0.0, 5.0, 8.0, 20.0]
trajectory:
  type: waypoints
  # t, x, y, z, yaw, stop
  waypoints: [ 0.0,  2.5, -3.0, 14.0, 0.0,     1,
               2.0,  2.3, -1.5, 14.4, 0.0,     0,
               3.5,  2.7,  0.0, 13.6, 0.0,     0,
               5.0,  2.3,  1.5, 14.4, 0.0,     0,
               6.5,  2.5,  3.0, 14.0, 0.0,     0,
               8.0,  2.7,  1.5, 13.6, 0.0,     0,
               9.5,  2.3,  0.0, 14.4, 0.0,     0,
              11.0,  2.5, -1.5, 14.0, 0.0,     0,
              14.5,  0.0, -2.0,  0.5, 3.14159, 0,
              16.0, -1.0, -1.0,  0.4, 3.14159, 0,
              17.5, -0.5,  0.5,  0.6, 3.14159, 0,
              19.0, -1.5,  2.0,  0.4, 3.14159, 0,
              20.5, -1.0,  3.0,  0.6, 3.14159, 0,
              22.0, -2.0,  1.5,  0.4, 3.14159, 0,
              23.5, -1.5,  0.0,  0.6, 3.14159, 0,
              25.0, -1.0, -1.5,  0.5, 3.14159, 1]
  yaw_mode: fixed
  tilt: true
cameras:
  - {name: cam0, orientation: forward, p_bc: [0.1, 0.0, 0.0], rate_hz: 20.0}
  - {name: cam1, orientation: down, p_bc: [0.0, 0.0, -0.05], rate_hz: 20.0}
