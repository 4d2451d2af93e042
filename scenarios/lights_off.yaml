# Thesis 7.6.1: ambient lights go out at t = 25 s (only the black level and the sensor noise stay)
# and, unlike the thesis's run, come back at t = 32 s so that failure detection and recovery can be
# measured (issue 5); forward depth camera (RealSense-like, unaffected) and downward grey camera.
# A dimmed-but-on variant (gain 0.08) is not a failure: CLAHE keeps all features tracked.
name: lights_off
duration_s: 40.0
seed: 7
scene:
  type: room
  size: [8.0, 8.0, 4.0]
  center: [0.0, 0.0, 2.0]
  clutter_boxes: 10
trajectory:
  type: lissajous
  center: [0.0, 0.0, 1.2]
  half_extent: [1.5, 1.5, 0.3]
  base_freq_hz: 0.06
cameras:
  - name: cam0
    orientation: forward
    p_bc: [0.1, 0.0, 0.0]
    rate_hz: 15.0
    distortion_model: none
    width: 640
    height: 480
    fx: 385.0
    fy: 385.0
    cx: 319.5
    cy: 239.5
    render: {exposure_schedule: [25.0, 0.0, 32.0, 1.0], noise_sigma: 1.5}
  - name: cam1
    orientation: down
    p_bc: [0.0, 0.0, -0.05]
    rate_hz: 20.0
    render: {exposure_schedule: [25.0, 0.0, 32.0, 1.0], noise_sigma: 1.5}
depth:
  - {camera: 0, min_range: 0.1, max_range: 10.0, noise_coeff: 0.002, hole_fraction: 0.01}
