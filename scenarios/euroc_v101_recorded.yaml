# A real flight re-rendered: the recorded EuRoC V1_01 ground truth (the 4.85 s excerpt in
# ../shared/data/euroc_v101_static) drives the camera poses, and the recorded ADIS16448 samples
# are copied into mav0/imu0 instead of being simulated. The stamps are the original ones
# (time_origin_ns = the ground truth's first stamp), the stereo pair has EuRoC's cam0/cam1
# intrinsics and extrinsics (T_BS of the sensor.yaml files as roll/pitch/yaw + position), and the
# scene is a textured stand-in for the Vicon room (EuRoC world frame, floor at z = 0).
name: euroc_v101_recorded
duration_s: 60.0   # the dataset ends with the recording (4.85 s)
seed: 11
time_origin_ns: 1403715273262142976
scene:
  type: room
  size: [8.0, 8.0, 3.5]
  center: [0.0, 0.0, 1.75]
  clutter_boxes: 10
  clutter_max_size: 1.0
trajectory:
  type: recorded
  file: ../../shared/data/euroc_v101_static/mav0/state_groundtruth_estimate0/data.csv
  smoothing_s: 0.1
imu:
  recorded: ../../shared/data/euroc_v101_static/mav0/imu0/data.csv
cameras:
  - name: cam0
    orientation: identity
    rpy_bc: [0.003757445, 0.025777291, 1.555925295]
    p_bc: [-0.0216401454975, -0.064676986768, 0.00981073058949]
    rate_hz: 20.0
    render: {noise_sigma: 1.5, vignetting: 0.3}
  - name: cam1
    orientation: identity
    rpy_bc: [0.017907313, 0.025392530, 1.558236681]
    p_bc: [-0.0198435579556, 0.0453689425024, 0.00786212447038]
    rate_hz: 20.0
    render: {noise_sigma: 1.5, vignetting: 0.3}
landmarks:
  count: 2000
