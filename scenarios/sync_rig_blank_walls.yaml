# A poor view for the master camera (thesis Ch. 5 motivation): the synchronized forward + downward
# rig of sync_rig_forward_down.yaml in a room whose walls and ceiling are nearly blank (value noise
# of 1 % contrast), without clutter boxes. The forward (master) camera sees the blank walls and a
# strip of floor near them; the downward camera sees the textured floor throughout.
name: sync_rig_blank_walls
duration_s: 20.0
seed: 6
scene:
  type: room
  size: [6.0, 6.0, 3.0]
  center: [0.0, 0.0, 1.5]
  clutter_boxes: 0
  walls: {type: low_texture}
  ceiling: {type: low_texture}
trajectory:
  type: lissajous
  center: [0.0, 0.0, 1.2]
  half_extent: [1.5, 1.5, 0.3]
  base_freq_hz: 0.08
cameras:
  - {name: cam0, orientation: forward, p_bc: [0.1, 0.0, 0.0], rate_hz: 20.0, phase_s: 0.0}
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
