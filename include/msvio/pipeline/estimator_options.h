#pragma once
/// @file Options of the estimator (config section `estimator`): the pipeline's own settings,
/// the failure thresholds, and the sections of the modules it wires (front-end, keyframes, IMU,
/// initialization, window).

#include "msvio/backend/sliding_window.h"
#include "msvio/core/params.h"
#include "msvio/frontend/feature_tracker.h"
#include "msvio/frontend/frontend_options.h"
#include "msvio/frontend/keyframe_selector.h"
#include "msvio/frontend/pseudo_keyframes.h"
#include "msvio/imu/imu_options.h"
#include "msvio/init/initializer.h"
#include "msvio/odom/odometry_options.h"

namespace msvio {

/// Failure thresholds checked after every optimization (thesis 4.4, Table 4.2).
struct FailureOptions {
  double max_position_jump_m = 1.0;      ///< newest-keyframe position change per optimization [m]
  double max_rotation_jump_deg = 50.0;   ///< newest-keyframe rotation change per optimization [deg]
  double max_acc_bias = 2.5;             ///< |b_a| [m/s^2]
  double max_gyro_bias = 1.0;            ///< |b_ω| [rad/s]
  double max_reprojection_rms_px = 5.0;  ///< persistent large reprojection error [px]
  int max_bad_reprojection_solves = 5;   ///< consecutive solves above the RMS limit [-]
  int min_tracked_features = 8;          ///< fewer trails in the window is a failure [-]
  /// Coasting on the IMU alone: while fewer than min_tracked_features features are tracked
  /// from the previous frame (lights off, lens covered, a blank wall) the window keeps its
  /// keyframes and the IMU-rate output continues; after this long it is a failure [s].
  double max_visual_outage_s = 1.5;
  /// Frames whose intensity standard deviation is below this carry no usable texture (dark or
  /// blank): the tracker is not run on them, so sensor noise never becomes features [DN].
  double min_image_contrast_dn = 2.0;
  /// An initialization whose first window solve needs a larger horizontal (world-frame)
  /// accelerometer bias is rejected and retried: over a short window a gravity-direction error
  /// and a horizontal bias are nearly indistinguishable, and the alignment (3.7.3) assumes
  /// b_a = 0, so a large one here is likely a tilted world frame (0.5 m/s^2 ≈ 2.9 deg; seen as
  /// 0.6-4.9 m/s^2 on rendered flights whose true bias is < 0.1 m/s^2, with 4-11 deg roll/pitch
  /// errors when accepted) [m/s^2].
  double max_init_acc_bias = 0.5;
  /// An initialization whose first window solve reprojects worse than this × the SfM bundle
  /// adjustment's RMS (and worse than max_init_rms_floor_px) is rejected and retried: vision
  /// alone fits the same observations at the SfM RMS, so a much larger RMS once the metric
  /// states are in means the alignment's scale or gravity (3.228-3.234) conflicts with the
  /// images. Seen on a rendered flight: SfM 0.34 px, window 1.55 px, scale 0.086, followed by
  /// 0.74 m / 6.5 deg errors; accepted attempts on five such flights have ratios of 0.7-1.3 [-].
  double max_init_rms_ratio = 3.0;
  /// Window RMS always accepted up to this [px]. 0.3 px, not 1 px: on the lights-off flight a
  /// re-initialization with SfM 0.134 px and window 0.47 px (3.5x) passed a 1 px floor and gave
  /// its segment 22 deg of rotation error; rejected, the next attempt 0.13 s later was good. Real
  /// images track at 0.3-0.5 px, so their SfM RMS makes the ratio, not the floor, decide.
  double max_init_rms_floor_px = 0.3;

  template <class V>
  void visitFields(V& v) {
    v("max_position_jump_m", max_position_jump_m, "[m] position change per optimization", Constraint::positive());
    v("max_rotation_jump_deg", max_rotation_jump_deg, "[deg] rotation change per optimization",
      Constraint::positive());
    v("max_acc_bias", max_acc_bias, "[m/s^2] largest plausible accelerometer bias", Constraint::positive());
    v("max_gyro_bias", max_gyro_bias, "[rad/s] largest plausible gyroscope bias", Constraint::positive());
    v("max_reprojection_rms_px", max_reprojection_rms_px, "[px] reprojection RMS regarded as failing",
      Constraint::positive());
    v("max_bad_reprojection_solves", max_bad_reprojection_solves, "[-] consecutive failing solves tolerated",
      Constraint::range(1, 1000));
    v("min_tracked_features", min_tracked_features, "[-] fewest trails in the window", Constraint::nonNegative());
    v("max_visual_outage_s", max_visual_outage_s, "[s] longest IMU-only coast with too few tracked features",
      Constraint::positive());
    v("min_image_contrast_dn", min_image_contrast_dn, "[DN] image std-dev below which a frame is dark/blank",
      Constraint::nonNegative());
    v("max_init_acc_bias", max_init_acc_bias, "[m/s^2] largest horizontal |b_a| accepted from the first window solve",
      Constraint::positive());
    v("max_init_rms_ratio", max_init_rms_ratio,
      "[-] first window solve's reprojection RMS rejected above this times the SfM RMS (and the floor)",
      Constraint::positive());
    v("max_init_rms_floor_px", max_init_rms_floor_px, "[px] first window solve's RMS always accepted up to this",
      Constraint::nonNegative());
  }
};

struct EstimatorOptions {
  int master_camera = 0;   ///< index of the camera that drives keyframes [-]
  int init_keyframes = 10; ///< keyframes in an initialization attempt [-]
  /// IMU gaps up to this long are bridged (preintegration interpolates across them); a longer
  /// gap cannot be trusted to connect the keyframes on either side, so the estimator resets and
  /// re-initializes after it, and the output marks the gap [s].
  double max_imu_gap_s = 1.0;
  double imu_gap_notice_s = 0.05;  ///< bridged gaps longer than this are reported as events [s]
  /// Real-time mode: the back-end (initialization, optimization, marginalization) runs on its
  /// own thread, so addImu()/addImage() return after the front-end work; a keyframe that finds
  /// the back-end busy waits, and a newer one replaces it. Not deterministic. false (default):
  /// everything on the caller's thread, bit for bit deterministic.
  bool realtime = false;
  /// Offline mode only: the back-end (IMU bookkeeping, visual health, keyframe optimization)
  /// runs on a second thread, at most one image behind the caller's front-end, fed by a
  /// blocking queue that never drops. Results are identical to false (sequential) bit for bit:
  /// the only back-end → front-end feedback, the gyro bias of the rotation prediction, is always
  /// taken from the back-end as it stood two images earlier (docs/pipeline.md).
  bool pipelined = true;
  /// The odometry manager's options (odom/): their keys sit directly in this section
  /// (`estimator.chain_segments`), as before the manager had a module of its own.
  OdometryOptions odometry;
  FrontendOptions frontend;
  KeyframeOptions keyframes;
  ImuOptions imu;
  InitializerOptions init;
  SlidingWindowOptions window;
  FailureOptions failure;
  /// Secondary cameras (thesis Ch. 5, docs/multicamera.md); off: the master camera only.
  MultiCameraOptions multicamera;

  /// Cross-section checks: the online time-offset estimate (App. E.2) is the master camera's, its
  /// observation shift (E.19) is not defined for a pseudo-keyframe (interpolated at the master's
  /// time), so multicamera.mode needs window.calibration.estimate_time_offset false.
  Status validate() const {
    if (multicamera.mode != MultiCameraMode::kOff && window.calibration.estimate_time_offset) {
      return Status::Error(
          "estimator.multicamera.mode other than off needs estimator.window.calibration.estimate_time_offset: "
          "false (the online time offset is estimated for the master camera only)");
    }
    if (multicamera.mode == MultiCameraMode::kAsynchronous && multicamera.interpolation == TrailInterpolation::kPose &&
        (window.solver != WindowSolverType::kCeres || window.calibration.estimate_extrinsics ||
         window.calibration.estimate_time_offset)) {
      // The interpolated reprojection factor (App. F) has up to four pose blocks: the native
      // solver's landmark residuals take two; the calibrated factors hold one keyframe pose.
      return Status::Error(
          "estimator.multicamera.interpolation: pose needs estimator.window.solver: ceres and "
          "estimator.window.calibration.estimate_extrinsics / estimate_time_offset false");
    }
    if (multicamera.mode == MultiCameraMode::kAsynchronous && multicamera.interpolation == TrailInterpolation::kImu &&
        window.calibration.estimate_extrinsics) {
      // The calibrated factor holds the extrinsic as a state; the IMU offset goes in front of it.
      return Status::Error(
          "estimator.multicamera.interpolation: imu needs estimator.window.calibration.estimate_extrinsics false");
    }
    const StereoMatcherOptions& st = multicamera.stereo;
    if (st.enabled && multicamera.mode != MultiCameraMode::kSynchronized) {
      return Status::Error(
          "estimator.multicamera.stereo.enabled needs estimator.multicamera.mode: synchronized");
    }
    if (st.enabled && st.camera == master_camera) {
      return Status::Errorf("estimator.multicamera.stereo.camera {} is the master camera", st.camera);
    }
    if (st.enabled && window.calibration.estimate_extrinsics) {
      // The cross-camera factors use the rig's extrinsics; the calibrated factors hold one camera's.
      return Status::Error(
          "estimator.multicamera.stereo.enabled needs estimator.window.calibration.estimate_extrinsics: "
          "false");
    }
    return Status::Ok();
  }

  template <class V>
  void visitFields(V& v) {
    v("master_camera", master_camera, "[-] camera that drives keyframes", Constraint::range(0, 15));
    v("init_keyframes", init_keyframes, "[-] keyframes per initialization attempt", Constraint::range(4, 100));
    v("max_imu_gap_s", max_imu_gap_s, "[s] longest IMU gap bridged; longer gaps reset and re-initialize",
      Constraint::positive());
    v("imu_gap_notice_s", imu_gap_notice_s, "[s] bridged IMU gaps longer than this are reported",
      Constraint::positive());
    odometry.visitFields(v);
    v("realtime", realtime,
      "[bool] back-end on its own thread (caller runs only the front-end; not deterministic); false: "
      "synchronous, bit-for-bit deterministic");
    v("pipelined", pipelined,
      "[bool] offline: back-end on a second thread one image behind the front-end (same results as "
      "false, faster on two cores)");
    v.section("frontend", frontend, "visual front-end (3.1)");
    v.section("keyframes", keyframes, "keyframe selection");
    v.section("imu", imu, "IMU noise and preintegration (3.2)");
    v.section("init", init, "visual-inertial initialization (3.7)");
    v.section("window", window, "sliding-window optimization (3.5-3.6)");
    v.section("failure", failure, "failure detection (4.4)");
    v.section("multicamera", multicamera, "secondary cameras: synchronized or asynchronous (Ch. 5)");
  }
};

}  // namespace msvio
