# Thesis 5.4.2 / Table 5.3 analogue (the parking-garage flight): a long spiral climb — three turns
# of radius 3.5 m in 60 s (1.1 m/s, velocity-aligned yaw; the radius weaves by ±0.5 m and the
# height by ±0.2 m every eighth of a turn, enough excitation for the initializer) from 1 m to 6 m
# in a 12 x 12 x 8 m hall
# with little clutter, lighting that changes during the flight (each camera's exposure dips to
# 30 % twice, at different times), forward camera cam0 at 20 Hz looking at walls 4-8 m away
# (weak parallax), downward camera cam1 at 15 Hz with a 13 ms phase and a 4 ms clock offset (as
# async_rig_forward_down.yaml) looking at a floor that recedes to 6 m. Elevation and heading error
# at the end for either camera alone and both: scripts/eval_spiral_climb.py, docs/multicamera.md.
name: spiral_climb
duration_s: 60.0
seed: 1
scene:
  type: room
  size: [12.0, 12.0, 8.0]
  center: [0.0, 0.0, 4.0]
  clutter_boxes: 6
  clutter_max_size: 1.0
trajectory:
  type: waypoints
  yaw_mode: velocity_aligned
  tilt: false  # level body: the horizontal accelerations reach the accelerometer (initializer excitation)
  waypoints: [
    0.00, 4.000, 0.000, 1.000, 0.0, 0,
    2.50, 2.121, 2.121, 1.008, 0.0, 0,
    5.00, 0.000, 4.000, 1.617, 0.0, 0,
    7.50, -2.121, 2.121, 1.425, 0.0, 0,
    10.00, -4.000, 0.000, 2.033, 0.0, 0,
    12.50, -2.121, -2.121, 1.842, 0.0, 0,
    15.00, -0.000, -4.000, 2.450, 0.0, 0,
    17.50, 2.121, -2.121, 2.258, 0.0, 0,
    20.00, 4.000, -0.000, 2.867, 0.0, 0,
    22.50, 2.121, 2.121, 2.675, 0.0, 0,
    25.00, 0.000, 4.000, 3.283, 0.0, 0,
    27.50, -2.121, 2.121, 3.092, 0.0, 0,
    30.00, -4.000, 0.000, 3.700, 0.0, 0,
    32.50, -2.121, -2.121, 3.508, 0.0, 0,
    35.00, -0.000, -4.000, 4.117, 0.0, 0,
    37.50, 2.121, -2.121, 3.925, 0.0, 0,
    40.00, 4.000, -0.000, 4.533, 0.0, 0,
    42.50, 2.121, 2.121, 4.342, 0.0, 0,
    45.00, 0.000, 4.000, 4.950, 0.0, 0,
    47.50, -2.121, 2.121, 4.758, 0.0, 0,
    50.00, -4.000, 0.000, 5.367, 0.0, 0,
    52.50, -2.121, -2.121, 5.175, 0.0, 0,
    55.00, 0.000, -4.000, 5.783, 0.0, 0,
    57.50, 2.121, -2.121, 5.592, 0.0, 0,
    60.00, 4.000, -0.000, 6.000, 0.0, 0
  ]
cameras:
  - name: cam0
    orientation: forward
    p_bc: [0.1, 0.0, 0.0]
    rate_hz: 20.0
    phase_s: 0.0
    render: {exposure_schedule: [12.0, 0.3, 19.0, 1.0, 38.0, 0.3, 45.0, 1.0]}
  - name: cam1
    orientation: down
    p_bc: [0.0, 0.0, -0.05]
    rate_hz: 15.0
    phase_s: 0.013
    time_offset_s: 0.004
    distortion_model: equidistant
    distortion_coeffs: [-0.0113, 0.0458, -0.0412, 0.0130]
    fx: 300.0
    fy: 300.0
    render: {exposure_schedule: [25.0, 0.3, 32.0, 1.0, 50.0, 0.3, 56.0, 1.0]}

