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
#include "msvio/sensors/calibration.h"
#include "msvio/sensors/image_frame.h"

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
  double max_init_rms_floor_px = 1.0;  ///< window RMS always accepted up to this [px]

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
  /// Publish every tracking segment in the first one's frame (thesis 4.4.2): at a
  /// re-initialization a 4-DOF transform (yaw + translation) puts the new segment's pose onto
  /// the IMU dead-reckoned pose from the end of the previous segment (after an IMU gap, which
  /// dead reckoning cannot cross, onto the last published pose). false: each segment in its own
  /// level frame.
  bool chain_segments = true;
  FrontendOptions frontend;
  KeyframeOptions keyframes;
  ImuOptions imu;
  InitializerOptions init;
  SlidingWindowOptions window;
  FailureOptions failure;

  template <class V>
  void visitFields(V& v) {
    v("master_camera", master_camera, "[-] camera that drives keyframes", Constraint::range(0, 15));
    v("init_keyframes", init_keyframes, "[-] keyframes per initialization attempt", Constraint::range(4, 100));
    v("max_imu_gap_s", max_imu_gap_s, "[s] longest IMU gap bridged; longer gaps reset and re-initialize",
      Constraint::positive());
    v("imu_gap_notice_s", imu_gap_notice_s, "[s] bridged IMU gaps longer than this are reported",
      Constraint::positive());
    v("chain_segments", chain_segments,
      "[bool] re-initialized segments continue the previous segment's frame (4-DOF, dead-reckoned)");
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
  }
};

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
  int tracked = 0;            ///< features of the keyframe tracked from the previous frame
  double reprojection_rms_px = 0.0;
};

class Estimator {
 public:
  using OutputCallback = std::function<void(const OdometryOutput&)>;

  /// cameras: the rig (calibrations as read from sensor.yaml); fails on bad options/calibration.
  static Result<std::unique_ptr<Estimator>> create(const EstimatorOptions& options,
                                                   const std::vector<CameraCalibration>& cameras);
  ~Estimator();

  /// Callbacks are never called concurrently; in real-time mode keyframe outputs and back-end
  /// events come from the back-end thread, IMU-rate outputs from the caller's; in pipelined
  /// offline mode all of them from the pipeline thread, in stream order (flush() to wait for
  /// them). Set them before the first measurement.
  void setKeyframeCallback(OutputCallback cb) { on_keyframe_ = std::move(cb); }
  void setImuRateCallback(OutputCallback cb) { on_imu_ = std::move(cb); }
  /// Called with a message whenever the status changes or a failure/reset happens.
  void setEventCallback(std::function<void(Timestamp, const std::string&)> cb) { on_event_ = std::move(cb); }

  /// IMU samples in time order; an out-of-order or duplicate sample is rejected (error, ignored).
  /// A gap longer than max_imu_gap_s resets the estimator (event), shorter ones are bridged.
  /// A keyframe waiting for IMU coverage (see addImage) is processed here.
  Status addImu(const ImuSample& sample);
  /// An image; frames of non-master cameras are ignored for now. Out-of-order frames and frames
  /// that precede the IMU stream are rejected with an error (the estimator is unchanged). A
  /// keyframe whose time the IMU does not cover yet (the IMU sample after it has not arrived)
  /// waits, and is processed with the IMU sample that covers it (a second one meanwhile drops
  /// the first: event "... the IMU stream stalled").
  Status addImage(const ImageFrame& frame);

  /// Blocks until the back-end has processed everything handed to it (real-time mode: every
  /// keyframe; pipelined offline mode: every measurement, so all callbacks have been called).
  /// Sequential offline mode: returns at once.
  void flush();

  // In real-time and pipelined mode call these after flush() (not synchronized with the back-end).
  EstimatorStatus status() const { return status_; }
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
  Estimator(const EstimatorOptions& options, std::vector<CameraCalibration> cameras, Camera master,
            FeatureTracker tracker, KeyframeSelector selector);
  void processKeyframe(const FeatureFrame& frame, KeyframeTiming& timing);
  void tryInitialize(KeyframeTiming& timing);
  bool checkFailure(const NavState& before, const NavState& after, const WindowSolveSummary& s, std::string& why);
  /// imu_continuous: the IMU stream is intact, so dead reckoning can bridge to the next segment.
  void reset(Timestamp t_ns, const std::string& why, bool imu_continuous = true);
  OdometryOutput toOutput(const NavState& x) const;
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
  std::vector<CameraCalibration> cameras_;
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
  std::optional<Pose> last_output_;  // last published keyframe pose, output frame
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
  std::vector<KeyframeTiming> timings_;
  OutputCallback on_keyframe_, on_imu_;
  std::function<void(Timestamp, const std::string&)> on_event_;
};

}  // namespace msvio
