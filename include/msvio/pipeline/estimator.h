#pragma once
/// @file The monocular visual-inertial estimator: front-end → keyframe selection →
/// visual-inertial initialization → sliding-window optimization → odometry (thesis Ch. 3-4).
///
/// Offline mode (default, STYLE 4): deterministic bit for bit (seeded RANSAC, one solver thread,
/// no wall clock in any decision). Sequential (pipelined: false): addImu() and addImage() run
/// everything on the caller's thread and call the output callbacks before returning. Pipelined
/// (default): the caller's thread runs the front-end, a second thread the back-end at most one
/// image behind, with the same results; callbacks come from that thread. Real-time mode
/// (EstimatorOptions::realtime): the caller's thread runs the front-end only and hands keyframes
/// to a back-end thread. Time stamps must increase per stream; images are used from the master
/// camera, and with estimator.multicamera.mode on from every camera of the rig (Ch. 5: the master
/// camera's keyframes drive the window, the others add pseudo-keyframes, docs/multicamera.md). Failure detection (4.4, Table 4.2) and
/// long IMU gaps reset the estimator, which re-initializes; every (re-)initialization starts a
/// new tracking segment (OdometryOutput::segment, segments()), which is how the gap is marked.
/// States, events and thresholds: docs/pipeline.md.

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "msvio/core/measurements.h"
#include "msvio/core/status.h"
#include "msvio/frontend/depth_lookup.h"
#include "msvio/frontend/stereo_matcher.h"
#include "msvio/imu/imu_options.h"
#include "msvio/odom/odometry_manager.h"
#include "msvio/odom/odometry_output.h"
#include "msvio/pipeline/backend_stage.h"
#include "msvio/pipeline/estimator_options.h"
#include "msvio/pipeline/frontend_stage.h"
#include "msvio/pipeline/stage_packets.h"
#include "msvio/pipeline/stage_shell.h"
#include "msvio/sensors/calibration.h"
#include "msvio/sensors/image_frame.h"
#include "msvio/sensors/rig.h"

namespace msvio {

// EstimatorStatus, OdometryOutput, TrackingSegment: msvio/odom/odometry_output.h;
// KeyframeTiming: msvio/pipeline/stage_packets.h.

/// The facade over the stages (docs/architecture.md, "Stages and one threading shell"): a
/// front-end stage per camera (pipeline/frontend_stage.h), the back-end stage
/// (pipeline/backend_stage.h), the odometry manager (odom/odometry_manager.h) and the threading
/// shell that connects them (pipeline/stage_shell.h).
class Estimator {
 public:
  using OutputCallback = std::function<void(const OdometryOutput&)>;

  /// rig: the sensors (io/rig_io.h loads it). The IMU noise is the rig's except where
  /// options.imu.noise_overrides marks a configured value (imuOptions() has what is used). The
  /// estimator works in the IMU frame and publishes the body frame; camera stamps enter on the
  /// IMU clock, t_imu = t_cam + time_offset_ns (docs/conventions.md). Fails on bad options or rig.
  static Result<std::unique_ptr<Estimator>> create(const EstimatorOptions& options, const Rig& rig);
  ~Estimator();

  /// Callbacks are never called concurrently; in real-time mode keyframe outputs and back-end
  /// events come from the back-end thread, IMU-rate outputs from the caller's; in pipelined
  /// offline mode all of them from the pipeline thread, in stream order (flush() to wait for
  /// them). Set them before the first measurement.
  void setKeyframeCallback(OutputCallback cb) { odom_.setKeyframeCallback(std::move(cb)); }
  void setImuRateCallback(OutputCallback cb) { odom_.setImuRateCallback(std::move(cb)); }
  /// Called with a message whenever the status changes or a failure/reset happens.
  void setEventCallback(std::function<void(Timestamp, const std::string&)> cb) { backend_.setEventCallback(std::move(cb)); }
  /// Called with each keyframe's timing as the keyframe finishes (from the thread that calls
  /// the keyframe callback). Once set, timings() stays empty: a long run keeps no row per
  /// keyframe in memory (`msvio run` streams them to timing.csv).
  void setTimingCallback(std::function<void(const KeyframeTiming&)> cb) { backend_.setTimingCallback(std::move(cb)); }

  /// IMU samples in time order; an out-of-order or duplicate sample is rejected (error, ignored).
  /// A gap longer than max_imu_gap_s resets the estimator (event), shorter ones are bridged.
  /// A keyframe waiting for IMU coverage (see addImage) is processed here.
  Status addImu(const ImuSample& sample);
  /// An image, stamped on its camera's clock (the rig's time offset puts it on the IMU clock,
  /// which every later stage and the outputs use); frames of a camera without a stage
  /// (usesCamera) are ignored. Out-of-order frames and frames
  /// that precede the IMU stream are rejected with an error (the estimator is unchanged). A
  /// keyframe whose time the IMU does not cover yet (the IMU sample after it has not arrived)
  /// waits, and is processed with the IMU sample that covers it (a second one meanwhile drops
  /// the first: event "... the IMU stream stalled").
  Status addImage(const ImageFrame& frame);
  /// The same with the depth frame registered to this image's camera (the same stamp or the
  /// nearest within estimator.aux.depth_image.sync_tolerance_s; null: none): when the camera is
  /// the auxiliary estimator's depth camera (depthCamera()) each tracked feature gets its depth
  /// (frontend/depth_lookup.h). A depth image of the wrong size or type is an error (the image
  /// itself is still used, its features without depth).
  Status addImage(const ImageFrame& frame, const DepthFrame* depth);
  /// The camera whose registered depth the auxiliary estimator uses (estimator.aux.velocity_source,
  /// docs/aux.md); −1: none (depth frames are then not needed).
  int depthCamera() const { return aux_depth_ ? aux_depth_->camera_index : -1; }
  /// Images of depthCamera() that came with / without a depth frame, and what the lookups found.
  struct DepthUse {
    int images_with_depth = 0, images_without_depth = 0;
    DepthLookupStats lookup;
  };
  const DepthUse& depthUse() const { return depth_use_; }
  /// A downward rangefinder reading on the IMU clock: used by the auxiliary estimator (4.3,
  /// docs/aux.md) when it runs (auxEnabled()), otherwise ignored. Readings out of time order are
  /// rejected with an error.
  Status addRange(const RangeSample& sample);
  /// The auxiliary estimator and the odometry state machine run (estimator.aux.mode: auto with a
  /// rangefinder in the rig, on, off). Then the IMU-rate callback gets the final stream.
  bool auxEnabled() const { return odom_.auxEnabled(); }
  /// The IMU-rate output is the final stream (source and state on every row): the auxiliary
  /// estimator, or the range-less rest mode (estimator.aux.rest, docs/aux.md).
  bool finalStream() const { return odom_.finalStream(); }
  /// Continuity of the final stream at its source switches (after flush()).
  SourceSwitchStats switchStats() const { return odom_.switchStats(); }
  /// The auxiliary estimator's counts, e.g. velocity corrections used and rejected (after flush()).
  std::optional<AuxStats> auxStats() const { return odom_.auxStats(); }

  /// Blocks until the back-end has processed everything handed to it (real-time mode: every
  /// keyframe; pipelined offline mode: every measurement, so all callbacks have been called).
  /// Sequential offline mode: returns at once.
  void flush();

  /// The IMU options in use: the configuration with the rig's noise applied (see create()).
  const ImuOptions& imuOptions() const { return options_.imu; }
  const Rig& rig() const { return rig_; }
  /// Whether images of camera cam_id are used: the master's always, the others' with
  /// multicamera.mode on (the dataset runner decodes only these).
  bool usesCamera(int cam_id) const;
  /// Each camera's calibration as the estimator uses it now, in the body frame (T_bc = T_bi T_ic):
  /// the rig's values, or the online estimate (window.calibration, App. E).
  std::vector<CameraCalibrationEstimate> calibration() const { return backend_.calibration(); }
  /// The accelerometer scale correction s in use, L_a' = (I + diag(s)) L_a (zero unless
  /// window.calibration.imu_intrinsics: acc_scale).
  Eigen::Vector3d accScale() const { return backend_.accScale(); }
  /// The IMU intrinsics L_a, L_ω in use and their σ: imu.L_a, imu.L_w, or the online estimate
  /// (window.calibration.imu_intrinsics, App. B.3).
  ImuIntrinsicsEstimate imuIntrinsics() const { return backend_.imuIntrinsics(); }

  // In real-time and pipelined mode call these after flush() (not synchronized with the back-end).
  EstimatorStatus status() const { return backend_.status(); }
  /// Every keyframe's timing, unless a timing callback takes them (setTimingCallback).
  const std::vector<KeyframeTiming>& timings() const { return backend_.timings(); }
  int resets() const { return backend_.resets(); }
  int initializationAttempts() const { return backend_.initializationAttempts(); }
  /// CPU time of the pipeline thread (pipelined offline mode; 0 otherwise) [s]: reported only.
  double backendThreadCpuSeconds() const { return shell_.pipelineCpuSeconds(); }
  /// Wall time the caller waited for the back-end (the rotation prediction's gyro bias, pipelined
  /// mode) [s]: reported only.
  double predictionWaitSeconds() const { return shell_.predictionWaitSeconds(); }
  /// Keyframes replaced while waiting for a busy back-end (real-time mode only).
  int droppedKeyframes() const { return backend_.droppedKeyframes(); }
  int notDerotatedPseudoKeyframes() const { return backend_.notDerotatedPseudoKeyframes(); }
  /// Tracking segments so far; the gaps between them are the times without odometry.
  const std::vector<TrackingSegment>& segments() const { return odom_.segments(); }

 private:
  Estimator(const EstimatorOptions& options, Rig rig, std::vector<CameraCalibration> cameras,
            std::vector<std::unique_ptr<FrontendStage>> stages, bool aux, std::optional<int> flow_camera,
            std::optional<DepthCalibration> aux_depth);
  /// Master-camera hand-over (MultiCameraOptions::handover): after each tracked frame, which
  /// camera clocks the keyframes; decided from the front-ends' results only (caller's thread), so
  /// every mode decides the same.
  void updateKeyframeClock(const FrontendResult& r);
  /// Synchronized stereo (5.1.1): once both images of an instant whose master frame is a keyframe
  /// have been tracked, matches the keyframe's features into the stereo camera (r.stereo, on the
  /// later of the two results).
  void matchStereo(const FrontendStage& fe, FrontendResult& r);

  EstimatorOptions options_;
  Rig rig_;  // as given: body-frame extrinsics, camera clocks
  // One front-end stage per camera, indexed by camera; null for a camera that is not used
  // (every secondary camera while multicamera.mode is off).
  std::vector<std::unique_ptr<FrontendStage>> frontends_;
  int clock_ = 0;                // the camera whose front-end decides keyframes
  std::vector<int> good_run_;    // per camera: consecutive frames tracking enough
  std::vector<int> poor_run_;    // per camera: consecutive frames tracking too little
  OdometryManager odom_;
  BackendStage backend_;
  std::optional<Timestamp> last_range_t_;
  std::optional<DepthCalibration> aux_depth_;  // the depth stream of the auxiliary velocity (7.5)
  DepthUse depth_use_;
  // Stereo matching (multicamera.stereo.enabled): the matcher, and the first image of an instant
  // (its contrast-equalized copy) while the other camera's is still to come.
  std::optional<StereoMatcher> stereo_;
  struct StereoHalf {
    Timestamp t_ns = 0;
    cv::Mat image;
    FeatureFrame features;  // the master keyframe's (left only)
  };
  std::optional<StereoHalf> stereo_left_, stereo_right_;
  std::optional<Timestamp> last_left_t_;  // the master camera's latest tracked frame
  StageShell shell_;  // last: its threads use the stages, so it stops before they go
};

}  // namespace msvio
