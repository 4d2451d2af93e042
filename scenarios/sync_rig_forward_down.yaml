# Synchronized forward + downward rig (thesis 5.1.1): the asynchronous rig of
# async_rig_forward_down.yaml with both cameras triggered together at 20 Hz, no phase difference and
# no clock offset, so a master keyframe and the downward frame of the same instant share one stamp.
name: sync_rig_forward_down
duration_s: 20.0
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
