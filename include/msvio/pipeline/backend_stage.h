#pragma once
/// @file The estimator's back-end stage: everything that reads or writes the estimation state —
/// the IMU buffer and its gaps, the visual health and outage failures (4.4), keyframes waiting for
/// IMU coverage, visual-inertial initialization (3.7), the sliding window (3.5-3.6), the failure
/// checks (4.4, Table 4.2), resets, and the online calibration (App. E) carried over resets. What
/// it estimates goes to the odometry manager (odom/), which publishes it.
///
/// It has two halves, both in stream order: the bookkeeping (addImu, addFrame), cheap, run where
/// the shell hands the front-end's output over; and the jobs (runJob: a keyframe's
/// optimization, or a reset), handed on through a StageLink — inline offline, to the real-time
/// worker thread in real-time mode. The state the two halves share is guarded by mutex(), which
/// the heavy steps hold only between their phases (docs/architecture.md, "Stages and one
/// threading shell"). The odometry manager is called only from here, under that lock.

#include <Eigen/Core>
#include <chrono>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "msvio/backend/sliding_window.h"
#include "msvio/core/measurements.h"
#include "msvio/frontend/pseudo_keyframes.h"
#include "msvio/odom/odometry_manager.h"
#include "msvio/pipeline/estimator_options.h"
#include "msvio/pipeline/stage_link.h"
#include "msvio/pipeline/stage_packets.h"
#include "msvio/selection/motion_prediction.h"
#include "msvio/sensors/calibration.h"
#include "msvio/sensors/imu_intrinsics.h"
#include "msvio/sensors/rig.h"

namespace msvio {

class BackendStage {
 public:
  using EventCallback = std::function<void(Timestamp, const std::string&)>;
  using TimingCallback = std::function<void(const KeyframeTiming&)>;

  /// options: with the rig's IMU noise applied; cameras: the rig's cameras in the IMU frame
  /// (T_bc holding T_ic); master_fx: the master camera's focal length [px]; odom: where the
  /// states go (outlives the stage).
  BackendStage(const EstimatorOptions& options, const Rig& rig, std::vector<CameraCalibration> cameras,
               double master_fx, OdometryManager& odom);
  BackendStage(const BackendStage&) = delete;
  BackendStage& operator=(const BackendStage&) = delete;

  void setEventCallback(EventCallback cb) { on_event_ = std::move(cb); }
  /// Once set, timings() stays empty (a long run keeps no row per keyframe in memory).
  void setTimingCallback(TimingCallback cb) { on_timing_ = std::move(cb); }
  /// Where the jobs go (the shell's job link, whose consumer is runJob). Set before any input.
  void setJobLink(StageLink<BackendJob>* jobs) { jobs_ = jobs; }
  /// The camera whose tracks go to the auxiliary estimator's flow (estimator.aux.flow_camera;
  /// -1: none). Set before any input.
  void setAuxFlowCamera(int cam_id) { aux_flow_camera_ = cam_id; }
  /// The future poses of the information-gain selection (estimator.window.selection.reference_file;
  /// null: constant velocity), for every window made from now on. Set before any input.
  void setMotionPredictor(std::shared_ptr<const selection::MotionPredictor> predictor) {
    predictor_ = std::move(predictor);
  }
  /// Called with the gyro bias as the stage begins each image (the prediction feedback).
  void setImageBegunHook(std::function<void(const Eigen::Vector3d&)> hook) {
    on_image_begun_ = std::move(hook);
  }

  /// The lock of the state shared with a job running on another thread (real-time mode).
  std::recursive_mutex& mutex() const { return mu_; }

  // Bookkeeping, in stream order; call with mutex() held. An exception becomes a reset with its
  // message (event "reset: back-end error: ..."), never an escape from the thread.
  void addImu(const ImuSample& s);
  void addFrame(FrontendResult& r);
  /// A rangefinder reading: to the auxiliary estimator (when the odometry manager has one).
  void addRange(const RangeSample& s);
  /// A job handed through the job link, in submission order.
  void runJob(BackendJob& job);
  /// After an exception: the window may be half updated, so it is dropped as after a failure.
  void recoverFromException(Timestamp t_ns, const std::string& what);
  /// Reports an event (serialized with every other callback).
  void emit(Timestamp t_ns, const std::string& what);

  /// The newest keyframe's gyro bias (zero after a reset); call with mutex() held.
  const Eigen::Vector3d& latestGyroBias() const { return latest_b_w_; }
  /// Each camera's calibration in the body frame (T_bc = T_bi T_ic): the rig's, or the estimate.
  std::vector<CameraCalibrationEstimate> calibration() const;
  Eigen::Vector3d accScale() const;
  /// The IMU intrinsics in use: the nominal ones, or the online estimate (App. B.3).
  ImuIntrinsicsEstimate imuIntrinsics() const;

  // Valid after the shell's flush() (not synchronized with a running job).
  EstimatorStatus status() const { return status_; }
  const std::vector<KeyframeTiming>& timings() const { return timings_; }
  int resets() const { return resets_; }
  int initializationAttempts() const { return init_attempts_; }
  int droppedKeyframes() const { return dropped_keyframes_; }
  /// Pseudo-keyframes interpolated plain although multicamera.derotate is on (no IMU across the
  /// bracket; PseudoKeyframeAssembler::notDerotated).
  int notDerotatedPseudoKeyframes() const { return assembler_ ? static_cast<int>(assembler_->notDerotated()) : 0; }

 private:
  void imuStep(const ImuSample& s);
  void frameStep(FrontendResult& r);
  /// A secondary camera's frame (Ch. 5): its tracked count, then the pseudo-keyframe assembly.
  void secondaryStep(FrontendResult& r);
  /// Synchronized secondary cameras may still deliver their frame of instant t_ns.
  bool awaitsSecondary(Timestamp t_ns) const { return assembler_ && assembler_->awaits(t_ns, clock_cam_); }
  /// Hands the waiting keyframe on (with the pseudo-keyframes completed so far).
  void submitPending();
  void submitKeyframe(FeatureFrame frame, const KeyframeTiming& timing, std::chrono::steady_clock::time_point t0);
  void submit(BackendJob job);
  void updateVisualHealth(Timestamp t_ns, int tracked, bool dark, double contrast);
  void finishKeyframe(const FeatureFrame& frame, const std::vector<FeatureFrame>& secondary, KeyframeTiming& timing,
                      std::chrono::steady_clock::time_point t0);
  void processKeyframe(const FeatureFrame& frame, const std::vector<FeatureFrame>& secondary, KeyframeTiming& timing);
  /// Adds pseudo-keyframes of keyframes already in the window (5.3.2); false: reset done.
  bool addLateSecondary(const std::vector<FeatureFrame>& secondary, Timestamp t_ns, Timestamp skip_t_ns);
  void tryInitialize(KeyframeTiming& timing);  // backend_stage_init.cpp
  bool checkFailure(const NavState& before, const NavState& after, const WindowSolveSummary& s,
                    std::string& why);
  /// imu_continuous: the IMU stream is intact, so dead reckoning can bridge to the next segment.
  void reset(Timestamp t_ns, const std::string& why, bool imu_continuous = true);
  void setStatus(EstimatorStatus s, Timestamp t_ns, const std::string& why);
  /// Hands the newest window state (with its covariance) to the odometry manager.
  void publish(const NavState& est);
  /// Bias-corrected angular rate L_ω (ω̂(t) − b_w) from the IMU buffer (interpolated) [rad/s].
  Eigen::Vector3d angularRate(Timestamp t_ns, const Eigen::Vector3d& b_w) const;
  std::vector<WindowObservation> toObservations(const FeatureFrame& f) const;
  void keepCalibration();  // after an optimization: the window's estimate becomes the current one
  std::optional<double> frameTimeOffset(const FeatureFrame& frame) const;
  void trimImuBuffer();

  /// R_{c(to) c(from)} of camera cam from the gyro samples (multicamera.derotate); nullopt when
  /// the IMU buffer does not cover the span.
  std::optional<Eigen::Quaterniond> cameraRotation(int cam, Timestamp from, Timestamp to) const;

  const EstimatorOptions options_;
  const Rig& rig_;  // the estimator's (outlives the stage): body-frame extrinsics, camera clocks
  // The cameras in the IMU frame (T_bc replaced by T_ic = T_bi⁻¹ T_bc): the estimator's body
  // frame is the IMU, so the window and initialization use these.
  const std::vector<CameraCalibration> cameras_;
  const double master_fx_;
  OdometryManager& odom_;
  StageLink<BackendJob>* jobs_ = nullptr;
  std::function<void(const Eigen::Vector3d&)> on_image_begun_;
  bool image_begun_ = false;  // the hook was called for the image addFrame() is processing
  // Real-time mode: mu_ guards everything the bookkeeping (caller's thread) and a job (worker)
  // both touch — IMU buffer, odometry manager, status, calibration, timings, callbacks.
  mutable std::recursive_mutex mu_;

  std::unique_ptr<SlidingWindow> window_;
  std::vector<ImuSample> imu_;             // time-ordered buffer covering the window and the latest frames
  std::optional<Timestamp> last_image_t_;  // last image the stage processed
  std::deque<FeatureFrame> init_frames_;   // keyframes collected for initialization
  // Ch. 5: the secondary cameras' pseudo-keyframes (multicamera.mode on; else empty). The
  // initialization uses the master camera only (5.3.4); the pseudo-keyframes of its keyframes
  // wait here and join the window once it exists (their trails triangulated from its poses).
  std::optional<PseudoKeyframeAssembler> assembler_;
  std::deque<FeatureFrame> init_secondary_;
  // Synchronized stereo matches (5.1.1) not yet handed on: they go with the next keyframe job,
  // like the pseudo-keyframes (their keyframe's, or an earlier one still in the window).
  std::vector<FeatureFrame> stereo_ready_;
  std::vector<int> tracked_by_camera_;  // features tracked in each camera's latest frame
  int aux_flow_camera_ = -1;            // the auxiliary estimator's downward camera (-1: none)
  std::shared_ptr<const selection::MotionPredictor> predictor_;  // information_gain's future poses
  int clock_cam_ = 0;  // the camera whose keyframes the stage receives (hand-over: not the master)
  // A keyframe decided before the IMU covers its time: processed by the next covering addImu().
  struct PendingKeyframe {
    FeatureFrame frame;
    KeyframeTiming timing;
    std::chrono::steady_clock::time_point t0;
  };
  std::optional<PendingKeyframe> pending_;
  // Each camera's calibration (App. E): the rig's values in the IMU frame, or the online estimate
  // of the last successful optimization; carried over re-initializations. Under mu_.
  std::vector<CameraCalibrationEstimate> calibration_;
  Eigen::Vector3d acc_scale_ = Eigen::Vector3d::Zero();   // under mu_, like calibration_
  Eigen::Vector3d acc_scale_sigma_ = Eigen::Vector3d::Zero();  // its σ (last solve), under mu_
  ImuIntrinsicsEstimate imu_intrinsics_;                       // L_a, L_ω in use and σ, under mu_
  std::optional<Timestamp> starved_since_;                // first frame of the current visual outage
  bool dark_ = false;                                     // the last frame was dark/blank
  bool tracking_ = false;                                 // a window exists (as the bookkeeping sees it)
  Eigen::Vector3d latest_b_w_ = Eigen::Vector3d::Zero();  // gyro bias for the rotation prediction
  EstimatorStatus status_ = EstimatorStatus::kInitializing;
  int bad_reprojection_solves_ = 0;
  int resets_ = 0;
  int init_attempts_ = 0;
  int dropped_keyframes_ = 0;
  std::vector<KeyframeTiming> timings_;  // empty when on_timing_ takes them
  TimingCallback on_timing_;
  EventCallback on_event_;
};

}  // namespace msvio
