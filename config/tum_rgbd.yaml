# Preset: TUM RGB-D benchmark folders (rgb.txt, depth.txt). Depth PNGs store 5000 units per
# metre; the intrinsics are TUM's ROS default for all freiburg sequences (no distortion).
dataset:
  use_depth: true
  tum_depth_scale: 0.0002
  tum_intrinsics: [525.0, 525.0, 319.5, 239.5]
  require_imu: false
