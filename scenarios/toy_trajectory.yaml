# Thesis 5.2.2 toy example: the trajectory of eq. 5.10-5.13 over 0 <= t <= 5 s, the camera of
# eq. 5.6-5.9 (p_bc = [0.0615, 0.015, -0.093] m; roll 3.064, pitch 0.016, yaw -1.611 rad) at 45 Hz,
# over a textured ground plane (the thesis's 49 point features are replaced by texture; landmarks.csv
# gives point features on the ground).
name: toy_trajectory
duration_s: 5.0
seed: 10
scene:
  type: outdoor
  center: [0.0, 0.0, 1.0]
  size: [4.0, 4.0, 2.0]
  floor: {type: mixed, texel_m: 0.01, feature_scale_m: 0.2}
trajectory:
  type: toy
cameras:
  - name: cam0
    orientation: identity
    rpy_bc: [3.064, 0.016, -1.611]
    p_bc: [0.0615, 0.015, -0.093]
    rate_hz: 45.0
    distortion_model: none
landmarks:
  count: 500
  max_range: 30.0
