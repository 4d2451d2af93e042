# msvio effective configuration (defaults)

# dataset readers: EuRoC/ASL, TUM-VI, TUM RGB-D (docs/formats.md)
dataset:
  # camera folders to read, e.g. [cam0]; empty reads every camN/
  cameras: []
  # merge imu0/ into the stream
  use_imu: true
  # merge depthN/ (EuRoC) or depth.txt (TUM RGB-D) into the stream
  use_depth: true
  # merge range0/ into the stream
  use_range: true
  # an EuRoC folder without imu0/ is an error
  require_imu: true
  # check at open that every data.csv row's image exists (missing: warn and skip the row)
  check_image_files: true
  # decode camera images as 8-bit grey (else as stored)
  grayscale: true
  # [m/unit] scale of 16-bit depth PNGs when depthN/sensor.yaml has none (> 0)
  depth_scale: 0.001
  # [m/unit] scale of TUM RGB-D depth PNGs (TUM: 1/5000) (> 0)
  tum_depth_scale: 0.0002
  # [px] fx fy cx cy of the TUM RGB-D colour camera (TUM's ROS default) (> 0)
  tum_intrinsics: [525.0, 525.0, 319.5, 239.5]
  # [-] warn when two IMU samples are more than this many periods apart (in [1, 1000000000])
  imu_gap_factor: 3.0
  # [-] log at most this many warnings of each kind (>= 0)
  max_logged_warnings: 20
