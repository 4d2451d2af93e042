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
/// camera (others are ignored until multi-camera lands). Failure detection (4.4, Table 4.2) and
/// long IMU gaps reset the estimator, which re-initializes; every (re-)initialization starts a
/// new tracking segment (OdometryOutput::segment, segments()), which is how the gap is marked.
/// States, events and thresholds: docs/pipeline.md.

#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "msvio/backend/sliding_window.h"
#include "msvio/core/params.h"
#include "msvio/core/status.h"
#include "msvio/frontend/feature_tracker.h"
#include "msvio/frontend/frontend_options.h"
#include "msvio/frontend/keyframe_selector.h"
#include "msvio/imu/imu_options.h"
#include "msvio/imu/propagator.h"
#include "msvio/init/initializer.h"
#include "msvio/pipeline/body_output.h"
#include "msvio/pipeline/estimator_options.h"
#include "msvio/sensors/calibration.h"
#include "msvio/sensors/rig.h"
#include "msvio/sensors/image_frame.h"

namespace msvio {

enum class EstimatorStatus { kWaitingForMotion, kInitializing, kTracking, kLost };
const char* toString(EstimatorStatus s);

/// One published state: at keyframe rate (after an optimization) or IMU rate (propagated).
struct OdometryOutput {
  Timestamp t_ns = 0;
  NavState state;
  /// Covariance of [δp, δθ, δv, δb_a, δb_ω] of the newest keyframe (4.1); empty at IMU rate.
  Eigen::MatrixXd covariance;
  EstimatorStatus status = EstimatorStatus::kInitializing;
  /// Tracking segment (0, 1, ...): a new one starts at every (re-)initialization. Each segment
  /// has its own level world frame (origin and yaw of its first keyframe, 3.7.4).
  int segment = 0;
};

/// A stretch of continuous tracking between two (re-)initializations.
struct TrackingSegment {
  int index = 0;
  Timestamp t_begin_ns = 0;  ///< first published keyframe [ns]
  Timestamp t_end_ns = 0;    ///< last published keyframe [ns]
  int keyframes = 0;         ///< keyframe states published in it
  Timestamp t_reset_ns = 0;  ///< when the failure was detected (0: not ended by a reset) [ns]
  std::string end_reason;    ///< why it ended (the reset message); empty while open / at the end
};

/// Per-keyframe timing, from the steady clock: reported, never used in a decision.
struct KeyframeTiming {
  Timestamp t_ns = 0;
  double frontend_ms = 0.0;
  double optimize_ms = 0.0;
  double marginalize_ms = 0.0;
  double total_ms = 0.0;
  int features = 0;           ///< feature trails in the optimization
  std::vector<int> features_per_camera;  ///< of them, per camera (index = cam_id; the selection, Ch. 6)
  int tracked = 0;            ///< features of the keyframe tracked from the previous frame
  double reprojection_rms_px = 0.0;
};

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
  void setKeyframeCallback(OutputCallback cb) { on_keyframe_ = std::move(cb); }
  void setImuRateCallback(OutputCallback cb) { on_imu_ = std::move(cb); }
  /// Called with a message whenever the status changes or a failure/reset happens.
  void setEventCallback(std::function<void(Timestamp, const std::string&)> cb) { on_event_ = std::move(cb); }
  /// Called with each keyframe's timing as the keyframe finishes (from the thread that calls
  /// the keyframe callback). Once set, timings() stays empty: a long run keeps no row per
  /// keyframe in memory (`msvio run` streams them to timing.csv).
  void setTimingCallback(std::function<void(const KeyframeTiming&)> cb) { on_timing_ = std::move(cb); }

  /// IMU samples in time order; an out-of-order or duplicate sample is rejected (error, ignored).
  /// A gap longer than max_imu_gap_s resets the estimator (event), shorter ones are bridged.
  /// A keyframe waiting for IMU coverage (see addImage) is processed here.
  Status addImu(const ImuSample& sample);
  /// An image, stamped on its camera's clock (the rig's time offset puts it on the IMU clock,
  /// which every later stage and the outputs use); frames of non-master cameras are ignored for now. Out-of-order frames and frames
  /// that precede the IMU stream are rejected with an error (the estimator is unchanged). A
  /// keyframe whose time the IMU does not cover yet (the IMU sample after it has not arrived)
  /// waits, and is processed with the IMU sample that covers it (a second one meanwhile drops
  /// the first: event "... the IMU stream stalled").
  Status addImage(const ImageFrame& frame);

  /// Blocks until the back-end has processed everything handed to it (real-time mode: every
  /// keyframe; pipelined offline mode: every measurement, so all callbacks have been called).
  /// Sequential offline mode: returns at once.
  void flush();

  /// The IMU options in use: the configuration with the rig's noise applied (see create()).
  const ImuOptions& imuOptions() const { return options_.imu; }
  const Rig& rig() const { return rig_; }
  /// Each camera's calibration as the estimator uses it now, in the body frame (T_bc = T_bi T_ic):
  /// the rig's values, or the online estimate (window.calibration, App. E).
  std::vector<CameraCalibrationEstimate> calibration() const;
  /// The accelerometer scale correction s in use, L_a' = (I + diag(s)) L_a (zero unless
  /// window.calibration.estimate_acc_scale).
  Eigen::Vector3d accScale() const;

  // In real-time and pipelined mode call these after flush() (not synchronized with the back-end).
  EstimatorStatus status() const { return status_; }
  /// Every keyframe's timing, unless a timing callback takes them (setTimingCallback).
  const std::vector<KeyframeTiming>& timings() const { return timings_; }
  int resets() const { return resets_; }
  int initializationAttempts() const { return init_attempts_; }
  /// CPU time of the pipeline thread (pipelined offline mode; 0 otherwise) [s]: reported only.
  double backendThreadCpuSeconds() const { return pipe_cpu_s_; }
  /// Keyframes replaced while waiting for a busy back-end (real-time mode only).
  int droppedKeyframes() const { return dropped_keyframes_; }
  /// Tracking segments so far; the gaps between them are the times without odometry.
  const std::vector<TrackingSegment>& segments() const { return segments_; }

 private:
  Estimator(const EstimatorOptions& options, Rig rig, std::vector<CameraCalibration> cameras, Camera master,
            FeatureTracker tracker, KeyframeSelector selector);
  void processKeyframe(const FeatureFrame& frame, KeyframeTiming& timing);
  void tryInitialize(KeyframeTiming& timing);
  bool checkFailure(const NavState& before, const NavState& after, const WindowSolveSummary& s, std::string& why);
  /// imu_continuous: the IMU stream is intact, so dead reckoning can bridge to the next segment.
  void reset(Timestamp t_ns, const std::string& why, bool imu_continuous = true);
  /// x (IMU frame, window's world) in the published world frame (segment chaining, 4.4.2).
  NavState chained(const NavState& x) const;
  /// An output of the chained IMU-frame state xc, in the body frame; omega_i: its corrected rate.
  OdometryOutput toOutput(const NavState& xc, const Eigen::Vector3d& omega_i) const;
  /// Bias-corrected angular rate L_ω (ω̂(t) − b_w) from the IMU buffer (interpolated) [rad/s].
  Eigen::Vector3d angularRate(Timestamp t_ns, const Eigen::Vector3d& b_w) const;
  void chainNewSegment(const NavState& est);
  void setStatus(EstimatorStatus s, Timestamp t_ns, const std::string& why);
  std::vector<WindowObservation> toObservations(const FeatureFrame& f) const;
  void trimImuBuffer();
  void finishKeyframe(const FeatureFrame& frame, KeyframeTiming& timing, std::chrono::steady_clock::time_point t0);
  std::optional<Eigen::Matrix3d> predictRotation(Timestamp t_ns, const Eigen::Vector3d& b_w) const;
  void updateVisualHealth(Timestamp t_ns, int tracked, bool dark, double contrast);
  void publish(const NavState& est);
  void emit(Timestamp t_ns, const std::string& what);

  /// What the front-end stage hands the back-end stage for one accepted master-camera image.
  struct FrameResult {
    bool accepted = false;    // false: rejected by the input checks, the back-end never sees it
    Timestamp t_ns = 0;
    bool dark = false;        // too little contrast: the tracker did not run
    double contrast = -1.0;   // intensity std-dev [DN]; -1: not measured (not 8-bit grey)
    int tracked = 0;          // features tracked from the previous frame
    bool is_keyframe = false;
    FeatureFrame frame;       // keyframes only
    KeyframeTiming timing;
    std::chrono::steady_clock::time_point t0;
  };
  // The two stages of addImu()/addImage(). Front-end stage (caller's thread in every mode):
  // input checks, the tracker's gyro buffer, tracking and keyframe selection. Back-end stage
  // (caller's thread; the pipeline thread when pipelined): everything that reads or writes the
  // estimator's state; it may hand heavy jobs on to the real-time worker.
  Status frontendImu(const ImuSample& s);
  Status frontendImage(const ImageFrame& frame, FrameResult& out);
  void backendImu(const ImuSample& s);
  void backendImage(FrameResult& r);
  // The back-end stage as every thread runs it: an exception becomes a reset with its message
  // (event "reset: back-end error: ..."), never an escape from the thread.
  void guardedBackendImu(const ImuSample& s);
  void guardedBackendImage(FrameResult& r);
  void beginBackendImage();  // records the prediction view of the image the back-end begins
  void recoverFromException(Timestamp t_ns, const std::string& what);
  bool pipelined() const { return options_.pipelined && !options_.realtime; }
  /// The gyro bias for the next image's rotation prediction (offline): the back-end's value as
  /// it began the image kPredictionLagImages before (a lag fixed by the data, not by threads).
  Eigen::Vector3d predictionGyroBias();
  void trimFrontendImu();
  void pipelineLoop();

  /// Work for the back-end: a keyframe, or a reset requested by the front-end side.
  struct BackendJob {
    enum class Kind { kKeyframe, kImuGap, kVisualOutage } kind = Kind::kKeyframe;
    FeatureFrame frame;
    KeyframeTiming timing;
    std::chrono::steady_clock::time_point t0;
    Timestamp t_ns = 0;
    std::string why;
    int segment = -1;  // kVisualOutage: the segment it was detected in
  };
  void submit(BackendJob job);
  void runJob(BackendJob& job);
  void workerLoop();

  EstimatorOptions options_;
  Rig rig_;                                // as given: body-frame extrinsics, camera clocks
  // The cameras in the IMU frame (T_bc replaced by T_ic = T_bi⁻¹ T_bc): the estimator's body
  // frame is the IMU, so the window, initialization and rotation prediction all use these.
  std::vector<CameraCalibration> cameras_;
  ImuToBody to_body_;                      // IMU-frame states → published body-frame outputs
  Camera master_;
  FeatureTracker tracker_;
  KeyframeSelector selector_;
  std::unique_ptr<SlidingWindow> window_;
  ImuPropagator propagator_;
  std::vector<ImuSample> imu_;  // time-ordered buffer covering the window and the latest frames
  // Front-end stage state (caller's thread only): its own copy of the IMU stream for the
  // rotation prediction, so it never reads the back-end's buffer.
  std::vector<ImuSample> fe_imu_;
  std::optional<Timestamp> be_last_image_t_;  // back-end stage: last image it processed
  std::deque<FeatureFrame> init_frames_;  // keyframes collected for initialization
  std::optional<Timestamp> last_image_t_;    // last accepted master-camera frame
  std::optional<Timestamp> last_tracked_t_;  // last frame the tracker ran on (not dark)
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
  Eigen::Vector3d acc_scale_ = Eigen::Vector3d::Zero();  // under mu_, like calibration_
  void keepCalibration();  // after an optimization: the window's estimate becomes the current one
  std::optional<double> frameTimeOffset(const FeatureFrame& frame) const;
  std::optional<Timestamp> starved_since_;  // first frame of the current visual outage
  bool dark_ = false;                        // the last frame was dark/blank
  std::vector<TrackingSegment> segments_;
  bool tracking_ = false;                    // a window exists (as the front-end side sees it)
  // Segment chaining (4.4.2): output pose = T_chain_ · window pose. coast_ dead-reckons from the
  // last keyframe of a segment that ended in a failure; its states are in coast_chain_'s frame.
  Pose T_chain_;
  bool chained_ = false;  // T_chain_ is not the identity (outputs are transformed)
  std::optional<ImuPropagator> coast_;
  Pose coast_chain_;
  std::optional<Pose> last_output_;  // last published keyframe pose: IMU frame, output world frame
  Eigen::Vector3d latest_b_w_ = Eigen::Vector3d::Zero();  // gyro bias for the rotation prediction
  int dropped_keyframes_ = 0;
  // Real-time mode. mu_ guards everything both threads touch (IMU buffer, propagator, status,
  // segments, timings, callbacks); the back-end holds it only between its heavy steps.
  mutable std::recursive_mutex mu_;
  std::condition_variable_any cv_;
  std::deque<BackendJob> jobs_;
  bool busy_ = false, stop_ = false;
  std::thread worker_;
  // Pipelined offline mode: a FIFO of stage items (never dropped) from the caller to pipe_worker_.
  // pipe_mu_ also guards the prediction views: views_b_w_ holds latest_b_w_ as the back-end
  // stage began each of its latest kPredictionLagImages + 1 images (the last is image
  // frames_begun_ - 1); frames_handed_ counts the images the front-end handed over.
  // The front-end may run this many images ahead of the back-end: one keyframe period (a
  // keyframe every ~2 images), so a keyframe's optimization overlaps the tracking of both.
  static constexpr int kPredictionLagImages = 2;
  /// addImu() waits while this many items are queued (an image-less stretch of IMU samples).
  static constexpr size_t kPipeQueueCapacity = 4096;
  using StageItem = std::variant<ImuSample, FrameResult>;
  std::mutex pipe_mu_;
  std::condition_variable pipe_cv_;
  std::deque<StageItem> pipe_queue_;
  bool pipe_busy_ = false, pipe_stop_ = false;
  std::thread pipe_worker_;
  std::deque<Eigen::Vector3d> views_b_w_;
  int64_t frames_begun_ = 0, frames_handed_ = 0;
  double pipe_cpu_s_ = 0.0;  // the pipeline thread's CPU time, updated under pipe_mu_
  EstimatorStatus status_ = EstimatorStatus::kInitializing;
  int bad_reprojection_solves_ = 0;
  int resets_ = 0;
  int init_attempts_ = 0;
  std::vector<KeyframeTiming> timings_;  // empty when on_timing_ takes them
  OutputCallback on_keyframe_, on_imu_;
  std::function<void(const KeyframeTiming&)> on_timing_;
  std::function<void(Timestamp, const std::string&)> on_event_;
};

}  // namespace msvio
