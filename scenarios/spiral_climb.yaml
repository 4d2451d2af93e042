# Thesis 5.4.2 / Table 5.3 analogue (the parking-garage flight): a long spiral climb — three turns
# of radius 3.5 m in 60 s (1.1 m/s, velocity-aligned yaw) from 1 m to 6 m in a 12 x 12 x 8 m hall
# with little clutter, lighting that changes during the flight (each camera's exposure dips to
# 30 % twice, at different times), forward camera cam0 at 20 Hz looking at walls 4-8 m away
# (weak parallax), downward camera cam1 at 15 Hz with a 13 ms phase and a 4 ms clock offset (as
# async_rig_forward_down.yaml) looking at a floor that recedes to 6 m. Elevation and heading error
# at the end for either camera alone and both: scripts/eval_spiral_climb.sh, docs/multicamera.md.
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
  tilt: true
  waypoints: [
    0.00, 3.500, 0.000, 1.000, 0.0, 0,
    2.50, 2.475, 2.475, 1.208, 0.0, 0,
    5.00, 0.000, 3.500, 1.417, 0.0, 0,
    7.50, -2.475, 2.475, 1.625, 0.0, 0,
    10.00, -3.500, 0.000, 1.833, 0.0, 0,
    12.50, -2.475, -2.475, 2.042, 0.0, 0,
    15.00, -0.000, -3.500, 2.250, 0.0, 0,
    17.50, 2.475, -2.475, 2.458, 0.0, 0,
    20.00, 3.500, -0.000, 2.667, 0.0, 0,
    22.50, 2.475, 2.475, 2.875, 0.0, 0,
    25.00, 0.000, 3.500, 3.083, 0.0, 0,
    27.50, -2.475, 2.475, 3.292, 0.0, 0,
    30.00, -3.500, 0.000, 3.500, 0.0, 0,
    32.50, -2.475, -2.475, 3.708, 0.0, 0,
    35.00, -0.000, -3.500, 3.917, 0.0, 0,
    37.50, 2.475, -2.475, 4.125, 0.0, 0,
    40.00, 3.500, -0.000, 4.333, 0.0, 0,
    42.50, 2.475, 2.475, 4.542, 0.0, 0,
    45.00, 0.000, 3.500, 4.750, 0.0, 0,
    47.50, -2.475, 2.475, 4.958, 0.0, 0,
    50.00, -3.500, 0.000, 5.167, 0.0, 0,
    52.50, -2.475, -2.475, 5.375, 0.0, 0,
    55.00, 0.000, -3.500, 5.583, 0.0, 0,
    57.50, 2.475, -2.475, 5.792, 0.0, 0,
    60.00, 3.500, -0.000, 6.000, 0.0, 0  ]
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
