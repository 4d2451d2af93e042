# Each camera of the synchronized forward + downward rig (sync_rig_forward_down.yaml) goes blind in
# turn for 5 s (lens covered: gain 0, only black level and noise): the forward camera from 6 to
# 11 s, the downward camera from 14 to 19 s (issue 13: master-camera hand-over).
name: sync_rig_blind_in_turn
duration_s: 24.0
seed: 6
scene:
  type: room
  size: [6.0, 6.0, 3.0]
  center: [0.0, 0.0, 1.5]
  clutter_boxes: 6
trajectory:
  type: lissajous
  center: [0.0, 0.0, 1.2]
  half_extent: [1.5, 1.5, 0.3]
  base_freq_hz: 0.08
cameras:
  - name: cam0
    orientation: forward
    p_bc: [0.1, 0.0, 0.0]
    rate_hz: 20.0
    phase_s: 0.0
    render: {exposure_schedule: [6.0, 0.0, 11.0, 1.0]}
  - name: cam1
    orientation: down
    p_bc: [0.0, 0.0, -0.05]
    rate_hz: 20.0
    phase_s: 0.0
    time_offset_s: 0.0
    distortion_model: equidistant
    distortion_coeffs: [-0.0113, 0.0458, -0.0412, 0.0130]
    fx: 300.0
    fy: 300.0
    render: {exposure_schedule: [14.0, 0.0, 19.0, 1.0]}
