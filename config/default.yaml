# msvio effective configuration (defaults)

# dataset readers: EuRoC/ASL, TUM-VI, TUM RGB-D (docs/formats.md)
dataset:
  # camera folders to read, e.g. [cam0]; empty reads every camN/
  cameras: []
  # feature mask PNG per camera read (same order; "" = none): non-zero where features may be, zero over rig parts in view
  masks: []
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

# the visual-inertial estimator (docs/backend.md, docs/frontend.md)
estimator:
  # [-] camera that drives keyframes (in [0, 15])
  master_camera: 0
  # [-] keyframes per initialization attempt (in [4, 100])
  init_keyframes: 10
  # [s] longest IMU gap bridged; longer gaps reset and re-initialize (> 0)
  max_imu_gap_s: 1.0
  # [s] bridged IMU gaps longer than this are reported (> 0)
  imu_gap_notice_s: 0.05
  # [bool] re-initialized segments continue the previous segment's frame (4-DOF, dead-reckoned)
  chain_segments: true
  # auxiliary estimator (4.3) and odometry state machine (4.4.1)
  aux:
    # auxiliary estimator and odometry state machine: auto (with a rangefinder), on (without one: needs the depth velocity), off (one of {auto, on, off})
    mode: "auto"
    # [-] downward camera of the flow velocity (4.3.1); -1: the master if it looks down, else the first that does (in [-1, 64])
    flow_camera: -1
    # auxiliary velocity: auto (depth when a depth stream is read, else planar_flow), planar_flow (4.3.1), depth (7.5) (one of {auto, planar_flow, depth})
    velocity_source: "auto"
    # feature depths from the registered depth image (7.3)
    depth_image:
      # [-] relative depth spread of the 4 pixels above which a feature gets no depth (> 0)
      edge_fraction: 0.05
      # [s] a depth frame belongs to its camera's image of the same stamp or the nearest within this (>= 0)
      sync_tolerance_s: 0.005
    # [bool] keep the auxiliary UKF running while nominal (a failure switches at once; Table 4.1 stops it)
    standby: true
    # odometry state machine (4.4.1)
    fsm:
      # [m] range above which takeoff is detected (> 0)
      takeoff_range_m: 0.25
      # [rad/s] angular rate above which takeoff is detected (> 0)
      takeoff_gyro_rad_s: 0.6
      # [m] range below which (and the rate) the vehicle is at rest (> 0)
      rest_range_m: 0.2
      # [rad/s] angular rate below which (and the range) it is at rest (> 0)
      rest_gyro_rad_s: 0.1
      # [s] how long the rest conditions must hold (>= 0)
      rest_dwell_s: 0.5
      # [m] range below which a tracking vehicle is landing (> 0)
      landing_range_m: 0.2
      # [m] without a rangefinder: the range input is the auxiliary altitude above its start plus this (>= 0)
      rangeless_ground_range_m: 0.12
      # [m/s] primary is safe: velocity difference to the auxiliary (> 0)
      max_velocity_diff_m_s: 0.1
      # [rad] primary is safe: roll and pitch differences (> 0)
      max_tilt_diff_rad: 0.035
      # [s] initialized but not safe this long: re-initialize (> 0)
      reinit_timeout_s: 3.0
    # rest without a rangefinder (held pose from the IMU's stillness)
    rest:
      # [bool] without a rangefinder: publish a held pose while the IMU is still, from the first sample
      enabled: false
      # IMU stillness test
      stillness:
        # [s] window of the IMU stillness test (in [0.02, 60])
        window_s: 1.0
        # [-] stillness: bound on the window-mean differences, in sigmas of the configured IMU white noise (> 0)
        threshold_sigmas: 9.0
        # [m/s^2] stillness: ||mean acc| - g| below this (> 0)
        gravity_tolerance_m_s2: 0.3
      # [m/s] a rest is entered again only below this output speed (> 0)
      max_speed_m_s: 0.02
      # [s] IMU dead reckoning from the held pose before the primary tracks, at most (>= 0)
      max_dead_reckoning_s: 1.5
      # [m] reported sigma of the held position (> 0)
      sigma_position_m: 0.001
      # [m/s] reported sigma of the held (zero) velocity (> 0)
      sigma_velocity_m_s: 0.01
    # [m] initial altitude sigma (4.39) (> 0)
    sigma_z0_m: 0.02
    # [s] the UKF counts as initialized this long after its start (>= 0)
    ready_after_s: 0.25
    # [m/s] initial velocity sigma (4.39) (> 0)
    sigma_v0_m_s: 0.05
    # [m/s^2] initial accelerometer-bias sigma (4.39) (> 0)
    sigma_ba0_m_s2: 0.1
    # [m/s^2/sqrt(Hz)] UKF acceleration process noise (4.44) (> 0)
    acc_noise_density: 0.05
    # [m/s^3/sqrt(Hz)] UKF bias process noise (4.44) (> 0)
    acc_bias_random_walk: 0.002
    # [-] N of the running velocity deviation (4.49) (in [2, 1000])
    velocity_std_window: 10
    # [m/s] s_base of the velocity noise (4.50) (> 0)
    velocity_sigma_base: 0.02
    # [-] s_scale of the velocity noise (4.50) (>= 0)
    velocity_sigma_scale: 1.0
    # [bool] running velocity deviation (4.49) from second differences (false: about the mean, the thesis')
    velocity_std_detrend: true
    # [-] chi-square gate of the velocity update (planar flow: 2 dof, depth: 3 dof; <= 0 off)
    velocity_gate: 20.0
    # [-] consecutive gated velocities after which the next is used ungated (in [0, 1000])
    velocity_gate_streak: 5
    # [m/s] sigma of the zero-velocity update at rest while the IMU is still (<= 0: off)
    zero_velocity_sigma_m_s: 0.01
    # [-] IMU samples of the stillness test (in [1, 10000])
    stationary_window: 20
    # [m/s^2] stillness: |mean |acc| - g| below this (> 0)
    stationary_acc_m_s2: 0.05
    # [rad/s] stillness: mean |gyro - bias| below this (> 0)
    stationary_gyro_rad_s: 0.05
    # [m/s] stillness: altitude slope over the last 0.5 s below this (> 0)
    stationary_climb_m_s: 0.03
    # [bool] hold the published height at rest like x, y and yaw, once the filter is ready and while still
    hold_height_at_rest: true
    # [s] time constant of the held height's offset fading out after the rest (0: at once) (>= 0)
    height_release_s: 1.0
    # [rad] roll/pitch sigma reported with the state (> 0)
    sigma_roll_pitch_rad: 0.01
    # [rad/sqrt(s)] growth of the reported yaw sigma (>= 0)
    yaw_random_walk: 0.002
    # unscented transform
    unscented:
      # [-] unscented transform spread (in [0.001, 1])
      alpha: 0.5
      # [-] unscented transform prior (2 for a Gaussian) (>= 0)
      beta: 2.0
      # [-] unscented transform secondary scaling (in [0, 10])
      kappa: 0.0
    # rangefinder altitude (4.3.2)
    altitude:
      # [m] shorter range readings are invalid (>= 0)
      min_range_m: 0.02
      # [m] altitude change between readings (beyond the speed bound) rejected as a jump (> 0)
      max_jump_m: 0.1
      # [m/s] vertical speed bound of the jump test (>= 0)
      max_vertical_speed_m_s: 3.0
      # [-] innovation gate of a range reading against the UKF's predicted altitude (> 0)
      gate_sigmas: 5.0
      # [m] smallest innovation gate of a range reading (>= 0)
      min_gate_m: 0.05
      # [-] consistent jumped readings after which the ground level moves (a floor step) (in [1, 1000])
      jump_accept_samples: 10
      # [-] low-pass weight of a new range reading (1: no filter) (in [0.01, 1])
      lowpass_alpha: 1.0
      # [rad] roll/pitch uncertainty in the altitude variance (>= 0)
      sigma_tilt_rad: 0.01
    # downward-camera flow velocity (4.3.1)
    flow:
      # [-] tracks shared by consecutive downward frames (and inliers) needed (in [3, 10000])
      min_features: 12
      # [-] normalized-plane residual of a planar-flow inlier (> 0)
      inlier_threshold: 0.004
      # [-] inlier fraction below which the ground is not planar (in [0, 1])
      min_inlier_fraction: 0.7
      # [-] floor of the normalized-plane noise in the velocity covariance (> 0)
      pixel_sigma: 0.0015
      # [m] no flow velocity below this camera height (>= 0)
      min_depth_m: 0.03
    # depth-aided 3D velocity (7.3, 7.5)
    depth:
      # [-] correspondences with depth (and inliers) needed for a velocity (in [3, 10000])
      min_features: 8
      # [-] normalized-plane reprojection error of an inlier (> 0)
      inlier_threshold: 0.004
      # [-] inlier fraction below which no velocity is given (in [0, 1])
      min_inlier_fraction: 0.5
      # [-] RANSAC hypotheses (pairs of correspondences) (in [1, 10000])
      ransac_iterations: 32
      # [-] normalized-plane noise of a tracked feature (> 0)
      pixel_sigma: 0.0015
      # [1/m] depth noise sigma = c d^2 (>= 0)
      depth_noise_coeff: 0.002
      # [m] floor of the depth noise sigma (> 0)
      depth_sigma_floor_m: 0.001
      # [rad] sigma of the gyro's frame-to-frame rotation, per axis (>= 0)
      rotation_sigma_rad: 0.0005
    # complementary attitude filter (4.3.4)
    attitude:
      # [1/s] complementary filter roll/pitch correction rate (>= 0)
      gain: 0.5
      # [1/s] complementary filter gyro-bias correction rate (>= 0)
      bias_gain: 0.02
      # [-] |acc| within this fraction of g for a correction (in [0, 1])
      acc_norm_tolerance: 0.05
      # [bool] take the estimated linear acceleration out of the accelerometer before the gravity correction
      compensate_acceleration: true
  # [bool] back-end on its own thread (caller runs only the front-end; not deterministic); false: synchronous, bit-for-bit deterministic
  realtime: false
  # [bool] offline: back-end on a second thread one image behind the front-end (same results as false, faster on two cores)
  pipelined: true
  # visual front-end (3.1)
  frontend:
    # contrast-limited adaptive histogram equalization (3.1.4)
    clahe:
      # [bool] equalize the image before detection and tracking
      enabled: true
      # [-] CLAHE contrast clip limit (> 0)
      clip_limit: 3.0
      # [tiles] CLAHE tiles per image side (in [1, 64])
      tile_grid: 8
    # Shi-Tomasi detection (3.1.1)
    detector:
      # [-] feature target per image (in [1, 100000])
      max_features: 150
      # [px] minimum separation between features (>= 0)
      min_distance_px: 20.0
      # [-] Shi-Tomasi quality relative to the best corner (in [1e-06, 1])
      quality_level: 0.01
      # [px] Shi-Tomasi structure-tensor window (in [2, 31])
      block_size: 3
      # [px] margin at the image edge without features (in [0, 1000])
      border_px: 8
      # [-] smallest deficit that triggers detection (in [1, 100000])
      min_new_features: 10
    # pyramidal Lucas-Kanade tracking (3.1.2)
    klt:
      # [px] LK window side (odd) (in [5, 101])
      window_px: 15
      # [-] pyramid levels above full resolution (in [0, 8])
      pyramid_levels: 3
      # [-] LK iterations per level (in [1, 1000])
      max_iterations: 30
      # [px] LK convergence threshold (> 0)
      epsilon: 0.01
      # [-] LK minimum spatial-gradient eigenvalue (>= 0)
      min_eig_threshold: 0.0001
      # [bool] track back and compare
      forward_backward_check: true
      # [px] forward-backward round-trip tolerance (> 0)
      fb_threshold_px: 0.5
      # [-] pyramid levels of the backward pass (in [0, 8])
      fb_pyramid_levels: 0
      # [bool] gyro-predicted LK start positions
      predict_with_rotation: true
      # [-] pyramid levels from a predicted start (in [0, 8])
      predicted_pyramid_levels: 1
    # RANSAC outlier rejection (3.1.2, 3.1.3)
    outliers:
      # epipolar RANSAC model (one of {essential, fundamental, none})
      epipolar_model: "essential"
      # [px] epipolar RANSAC inlier threshold (> 0)
      epipolar_threshold_px: 1.0
      # [-] RANSAC confidence (in [0.5, 0.999999])
      confidence: 0.999
      # [-] epipolar RANSAC iteration cap (in [1, 100000])
      max_iterations: 500
      # [-] fewest correspondences for a RANSAC stage (in [8, 100000])
      min_points: 12
      # [bool] gyro-aided 2-point RANSAC (3.1.3)
      two_point_ransac: true
      # [px] 2-point RANSAC inlier threshold (> 0)
      two_point_threshold_px: 1.0
      # [-] 2-point RANSAC iteration cap (in [1, 100000])
      two_point_max_iterations: 200
      # [px] parallax above which 2-point inliers must have positive depth (> 0)
      cheirality_min_parallax_px: 5.0
      # [-] RANSAC seed (>= 0)
      seed: 20240601
  # keyframe selection
  keyframes:
    # [Hz] keyframe rate to hold (Fig. 3.2) (> 0)
    target_rate_hz: 10.0
    # [-] earliest early keyframe, fraction of 1/rate (in [0, 1])
    min_interval_fraction: 0.5
    # [px] median parallax that triggers a keyframe (0 = off) (>= 0)
    parallax_trigger_px: 30.0
    # [-] tracked fraction below which a keyframe is made (0 = off) (in [0, 1])
    min_tracked_ratio: 0.5
    # [-] tracked count below which a keyframe is made (0 = off) (>= 0)
    min_tracked: 20
  # IMU noise and preintegration (3.2)
  imu:
    # [m/s^2/sqrt(Hz)] accelerometer white noise density; set in a config file it overrides the dataset's imu0/sensor.yaml (> 0)
    acc_noise_density: 0.002
    # [rad/s/sqrt(Hz)] gyroscope white noise density; set in a config file it overrides imu0/sensor.yaml (> 0)
    gyro_noise_density: 0.00016968
    # [m/s^3/sqrt(Hz)] accelerometer bias random walk; set in a config file it overrides imu0/sensor.yaml (> 0)
    acc_random_walk: 0.003
    # [rad/s^2/sqrt(Hz)] gyroscope bias random walk; set in a config file it overrides imu0/sensor.yaml (> 0)
    gyro_random_walk: 1.9393e-05
    # [m/s^2] magnitude of gravity (in [9, 10.5])
    gravity_magnitude: 9.81
    # [m/s^2] accelerometer bias change that triggers re-propagation (> 0)
    repropagate_acc_bias_threshold: 0.1
    # [rad/s] gyroscope bias change that triggers re-propagation (> 0)
    repropagate_gyro_bias_threshold: 0.01
    # [-] change of an entry of L_a or L_w (online IMU intrinsics) that triggers re-propagation (> 0)
    repropagate_intrinsics_threshold: 0.002
    # [-] accelerometer scale/misalignment (lower triangular), thesis 3.8
    L_a: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    # [-] gyroscope scale/misalignment (full), thesis 3.9
    L_w: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    # [samples] IMU samples buffered for re-propagation (in [16, 1000000])
    propagator_buffer_size: 4000
    # [m/s^2] accelerometer readings beyond this on any axis are rejected (in [10.5, 1000000])
    max_acc_m_s2: 160.0
    # [rad/s] gyroscope readings beyond this on any axis are rejected (in [0.1, 1000000])
    max_gyro_rad_s: 35.0
  # visual-inertial initialization (3.7)
  init:
    # [m/s^2] acceleration std-dev needed to initialize (>= 0)
    min_acc_excitation: 0.25
    # [px] stereo initialization at rest: largest median image motion over the window (> 0)
    rest_max_parallax_px: 1.0
    # structure from motion (3.7.1)
    sfm:
      # [-] features shared with the newest keyframe (in [8, 10000])
      min_correspondences: 30
      # [px] mean parallax to the newest keyframe (> 0)
      min_parallax_px: 20.0
      # [-] essential-matrix RANSAC inliers required (in [5, 10000])
      min_inliers: 20
      # [px] RANSAC inlier threshold (> 0)
      ransac_threshold_px: 1.0
      # [-] RANSAC confidence (in [0.5, 0.999999])
      ransac_confidence: 0.999
      # [px] triangulated points above are dropped (> 0)
      max_reprojection_px: 3.0
      # [deg] minimum ray angle for triangulation (>= 0)
      min_triangulation_angle_deg: 1.0
      # [-] points needed for PnP (in [6, 10000])
      min_pnp_points: 12
      # [px] acceptance threshold on the final BA RMS error (> 0)
      max_ba_rms_px: 1.5
      # [-] bundle adjustment iterations (in [1, 1000])
      ba_max_iterations: 50
      # [-] RANSAC seed (>= 0)
      seed: 42
    # visual-inertial alignment (3.7.2-3.7.3)
    alignment:
      # [-] gravity refinement passes (in [1, 100])
      gravity_refinement_iterations: 4
      # [m/s^2] allowed |g| error of the unconstrained solution (> 0)
      gravity_magnitude_tolerance: 2.0
      # [-] gyroscope bias passes (in [1, 10])
      gyro_bias_iterations: 2
      # [rad/s] largest plausible gyroscope bias (> 0)
      max_gyro_bias: 0.2
  # sliding-window optimization (3.5-3.6)
  window:
    # [-] keyframes in the window (in [3, 100])
    window_size: 10
    # [-] feature trails per optimization (in [1, 10000])
    max_features: 150
    # [-] observing keyframes before a trail is used (in [2, 100])
    min_feature_keyframes: 2
    # [px] observation noise standard deviation (> 0)
    pixel_noise_px: 1.0
    # [-] Cauchy loss scale on whitened residuals (> 0)
    cauchy_scale: 1.0
    # [m] smallest usable feature depth (> 0)
    min_depth_m: 0.1
    # [m] largest usable feature depth (> 0)
    max_depth_m: 200.0
    # [s] IMU factors spanning longer are dropped (> 0)
    max_imu_factor_dt_s: 10.0
    # [px] parallax to marginalize the oldest keyframe (>= 0)
    keyframe_parallax_px: 10.0
    # [bool] two-way criterion on translation-only parallax (rotation removed) with a visual-tie guard
    parallax_without_rotation: false
    # [px] reprojection error that removes an observation (> 0)
    outlier_threshold_px: 3.0
    # [px] reprojection error that excludes an observation from triangulation (> 0)
    triangulation_threshold_px: 10.0
    # [deg] a stereo pair at the anchor gives a trail's first depth when its rays are this far apart (in [0, 90])
    stereo_min_parallax_deg: 0.5
    # trust-region strategy (one of {dogleg, lm})
    trust_region: "dogleg"
    # native (structure-exploiting, fast) or ceres (reference) (one of {native, ceres})
    solver: "native"
    # [-] solver iterations (in [1, 1000])
    max_iterations: 8
    # [-] relative cost change that ends a solve (> 0)
    function_tolerance: 1e-06
    # [-] relative step length that ends a solve (> 0)
    parameter_tolerance: 1e-08
    # [s] solver time limit, 0 = none (deterministic) (>= 0)
    max_solver_time_s: 0.0
    # marginalize instead of discarding old keyframes
    use_marginalization: true
    # [bool] only trails of the last solve enter the marginalization prior (others lose their anchor observation)
    marginalize_only_solved_trails: true
    # [-] trails kept in the window at a marginalization (the longest tracked ones drop their anchor observation instead of entering the prior); 0 = none (in [0, 10000])
    min_trails_after_marginalization: 20
    # re-anchor marginalized trails and reuse their observations (VINS-Mono; double counts)
    reuse_marginalized_observations: false
    # linearize states held by the marginalization prior at the prior's point (consistency)
    first_estimate_jacobians: false
    # anchored_bearing (anchor observation is a measurement) or inverse_depth (thesis 3.136, anchor exact) (one of {anchored_bearing, inverse_depth})
    landmark_model: "anchored_bearing"
    # marginalization (3.6)
    marginalization:
      # [-] eigenvalues <= this are dropped (thesis 3.207) (> 0)
      eigenvalue_threshold: 1e-08
    # gauge prior (4.2)
    gauge:
      # [m] gauge prior standard deviation of the first position (> 0)
      sigma_position: 0.01
      # [rad] gauge prior standard deviation of the first yaw (> 0)
      sigma_yaw: 0.0001
      # what the yaw row pins: zyx (the body's ZYX Euler yaw, thesis 4.7), heading (the turn about the world vertical; for a body far from level, e.g. an x-up IMU) or auto (zyx when the first pose's body z axis is within 45 deg of the vertical, else heading) (one of {auto, zyx, heading})
      yaw: "auto"
      # keyframe of the initial window the gauge prior holds: oldest (thesis 4.2.3) or newest (the first published state, so the published covariance is relative to it) (one of {oldest, newest})
      keyframe: "oldest"
    # prior on the first keyframe's IMU biases (not in the thesis: bias_prior.h)
    bias_prior:
      # [m/s^2] prior std of the first accelerometer bias (0 = none) (>= 0)
      sigma_acc_bias: 0.2
      # [rad/s] prior std of the first gyroscope bias (0 = none) (>= 0)
      sigma_gyro_bias: 0.05
    # online camera-IMU calibration (App. E)
    calibration:
      # [bool] estimate each camera's extrinsic T_ic online (App. E.1)
      estimate_extrinsics: false
      # [bool] estimate each camera's time offset online (App. E.2; needs the anchored_bearing landmark model)
      estimate_time_offset: false
      # [rad] prior std of the extrinsic rotation (> 0)
      prior_rotation_rad: 0.035
      # [m] prior std of the extrinsic translation (> 0)
      prior_translation_m: 0.03
      # [s] prior std of the time offset (> 0)
      prior_time_offset_s: 0.02
      # [s] a time-offset estimate this far from its prior is a divergence (> 0)
      max_time_offset_change_s: 0.1
      # IMU intrinsics estimated online (App. B.3): none, acc_scale (the diagonal of L_a, as a scale of imu.L_a) or full (all of L_a and L_w, as corrections of imu.L_a, imu.L_w) (one of {none, acc_scale, full})
      imu_intrinsics: "none"
      # [-] prior std of the accelerometer scale correction (acc_scale) or of L_a's diagonal (full) (> 0)
      prior_acc_scale: 0.02
      # [-] prior std of L_a's off-diagonal entries (imu_intrinsics: full) (> 0)
      prior_acc_misalignment: 0.0175
      # [-] prior std of L_w's diagonal (imu_intrinsics: full) (> 0)
      prior_gyro_scale: 0.02
      # [-] prior std of L_w's off-diagonal entries (imu_intrinsics: full) (> 0)
      prior_gyro_misalignment: 0.0175
    # which trails enter each optimization, budget max_features (3.5.2, Ch. 6)
    selection:
      # trail selection: longest (3.5.2), information_gain (Ch. 6), even_split (5.3.3), random (one of {longest, information_gain, even_split, random})
      strategy: "longest"
      # [-] predicted future keyframes of the information gain (6.1) (in [1, 100])
      horizon_keyframes: 5
      # [s] time between predicted keyframes; 0 = mean spacing of the window's keyframes (in [0, 10])
      keyframe_spacing_s: 0.1
      # [-] information_gain: newest keyframes of the current window scored with the trails' actual observations, besides the predicted ones; 0 = the coming window only (6.1) (in [0, 100])
      window_keyframes: 10
      # [m] sigma_imu of the IMU information M_imu = I / sigma_imu^2 (6.3) (> 0)
      sigma_imu_m: 0.1
      # information_gain: states scored: position (6.7) or pose (positions and attitudes) (one of {position, pose})
      information_states: "position"
      # [rad] information_states pose: sigma of the attitude prior I / sigma^2 of each future keyframe (> 0)
      sigma_imu_rad: 0.01
      # [bool] weight predicted observations by 1/(sigma_theta * distance)^2; false = unweighted (6.20)
      weight_by_distance: true
      # [bool] keep the previous optimization's trails that are still candidates (H of 6.1), choose the rest
      keep_selected: true
      # [bool] information_gain: lazy greedy (same result as Alg. 1, fewer evaluations)
      lazy: true
      # [bool] information_gain: p_l = Shi-Tomasi score / the camera's largest (6.7); false = p_l = 1 (6.3)
      quality_weights: false
      # [bool] report each keyframe's features with whether they were optimized (msvio run --selection-features: selection.csv)
      record_features: false
      # [-] seed of random / even_split (>= 0)
      seed: 1
      # information_gain: TUM file of the planned body poses (future poses of the selection, aligned by yaw and position at the newest keyframe); empty = constant-velocity extrapolation
      reference_file: ""
  # failure detection (4.4)
  failure:
    # [m] position change per optimization (> 0)
    max_position_jump_m: 1.0
    # [deg] rotation change per optimization (> 0)
    max_rotation_jump_deg: 50.0
    # [m/s^2] largest plausible accelerometer bias (> 0)
    max_acc_bias: 2.5
    # [rad/s] largest plausible gyroscope bias (> 0)
    max_gyro_bias: 1.0
    # [px] reprojection RMS regarded as failing (> 0)
    max_reprojection_rms_px: 5.0
    # [-] consecutive failing solves tolerated (in [1, 1000])
    max_bad_reprojection_solves: 5
    # [-] fewest trails in the window (>= 0)
    min_tracked_features: 8
    # [s] longest IMU-only coast with too few tracked features (> 0)
    max_visual_outage_s: 1.5
    # [DN] image std-dev below which a frame is dark/blank (>= 0)
    min_image_contrast_dn: 2.0
    # [m/s^2] largest horizontal |b_a| accepted from the first window solve (> 0)
    max_init_acc_bias: 0.5
    # [-] first window solve's reprojection RMS rejected above this times the SfM RMS (and the floor) (> 0)
    max_init_rms_ratio: 3.0
    # [px] first window solve's RMS always accepted up to this (>= 0)
    max_init_rms_floor_px: 0.3
  # secondary cameras: synchronized or asynchronous (Ch. 5)
  multicamera:
    # secondary cameras: off (master only), synchronized (5.1.1), asynchronous (trail interpolation, 5.2) (one of {off, synchronized, asynchronous})
    mode: "off"
    # asynchronous: linear (5.4) or quadratic (5.5) trail interpolation, pose (App. F pose interpolation; window.solver: ceres), or imu (each frame at its own time, the keyframe state propagated with the IMU) (one of {linear, quadratic, pose, imu})
    interpolation: "linear"
    # [s] synchronized: largest stamp difference of one instant (in [0, 0.1])
    sync_tolerance_s: 0.001
    # [s] asynchronous: largest gap between the frames interpolated from (> 0)
    max_frame_gap_s: 0.15
    # [bool] asynchronous: weight a pseudo-observation by its estimated interpolation error (next-order interpolant) added to the pixel noise
    interpolation_noise: false
    # [bool] asynchronous linear/quadratic: rotate each frame's observations to the keyframe's camera orientation with the gyro before interpolating (only the translational motion is interpolated)
    derotate: true
    # [bool] another camera takes over the keyframe clock while the clock camera tracks too little (no reset)
    handover: false
    # [-] poor frames of the clock camera before it hands the clock over (in [1, 1000])
    handover_frames: 3
    # [-] good frames of the master camera before it takes the clock back (in [1, 1000])
    handback_frames: 10
    # synchronized stereo: master keyframe features matched left->right (5.1.1)
    stereo:
      # [bool] match the master's keyframe features into the stereo camera (5.1.1)
      enabled: false
      # [-] the secondary camera matched into (overlapping the master) (in [0, 15])
      camera: 1
      # [bool] the stereo camera's own tracks stay landmarks of their own besides the matches
      keep_secondary_tracks: true
      # [px] LK window side (odd) (in [5, 63])
      window_px: 15
      # [-] LK pyramid levels above the base image (in [0, 6])
      pyramid_levels: 3
      # [-] LK iterations per level (in [1, 100])
      max_iterations: 30
      # [m] depth of the initial guess when the feature's depth is unknown (> 0)
      nominal_depth_m: 3.0
      # [px] forward-backward check threshold (> 0)
      max_fb_error_px: 0.5
      # [px] largest distance from the epipolar line (> 0)
      epipolar_threshold_px: 1.5
      # [m] matches whose rays meet nearer (or behind a camera) are rejected (> 0)
      min_depth_m: 0.1
