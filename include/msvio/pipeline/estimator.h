#pragma once
/// @file The monocular visual-inertial estimator: front-end → keyframe selection →
/// visual-inertial initialization → sliding-window optimization → odometry (thesis Ch. 3-4).
///
/// Synchronous core (STYLE 4): addImu() and addImage() run on the caller's thread and call the
/// output callbacks before returning, so offline runs are deterministic bit for bit (seeded
/// RANSAC, one solver thread, no wall clock in any decision). Time stamps must increase per
/// stream; images are used from the master camera (others are ignored until multi-camera lands).
/// Failure detection (4.4, Table 4.2) resets the estimator and re-initializes; the output marks
/// the gap through its status.

#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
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
  }
};

struct EstimatorOptions {
  int master_camera = 0;   ///< index of the camera that drives keyframes [-]
  int init_keyframes = 10; ///< keyframes in an initialization attempt [-]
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
};

/// Per-keyframe timing, from the steady clock: reported, never used in a decision.
struct KeyframeTiming {
  Timestamp t_ns = 0;
  double frontend_ms = 0.0;
  double optimize_ms = 0.0;
  double marginalize_ms = 0.0;
  double total_ms = 0.0;
  int features = 0;
  double reprojection_rms_px = 0.0;
};

class Estimator {
 public:
  using OutputCallback = std::function<void(const OdometryOutput&)>;

  /// cameras: the rig (calibrations as read from sensor.yaml); fails on bad options/calibration.
  static Result<std::unique_ptr<Estimator>> create(const EstimatorOptions& options,
                                                   const std::vector<CameraCalibration>& cameras);
  ~Estimator();

  void setKeyframeCallback(OutputCallback cb) { on_keyframe_ = std::move(cb); }
  void setImuRateCallback(OutputCallback cb) { on_imu_ = std::move(cb); }
  /// Called with a message whenever the status changes or a failure/reset happens.
  void setEventCallback(std::function<void(Timestamp, const std::string&)> cb) { on_event_ = std::move(cb); }

  /// IMU samples in time order; an out-of-order or duplicate sample is rejected (error, ignored).
  Status addImu(const ImuSample& sample);
  /// An image; frames of non-master cameras are ignored for now. Out-of-order frames, and
  /// frames not covered by IMU samples yet, are rejected with an error (the estimator is unchanged).
  Status addImage(const ImageFrame& frame);

  EstimatorStatus status() const { return status_; }
  const std::vector<KeyframeTiming>& timings() const { return timings_; }
  int resets() const { return resets_; }
  int initializationAttempts() const { return init_attempts_; }

 private:
  Estimator(const EstimatorOptions& options, std::vector<CameraCalibration> cameras, Camera master,
            FeatureTracker tracker, KeyframeSelector selector);
  void processKeyframe(const FeatureFrame& frame, KeyframeTiming& timing);
  void tryInitialize(KeyframeTiming& timing);
  bool checkFailure(const NavState& before, const NavState& after, const WindowSolveSummary& s, std::string& why);
  void reset(Timestamp t_ns, const std::string& why);
  void setStatus(EstimatorStatus s, Timestamp t_ns, const std::string& why);
  std::vector<WindowObservation> toObservations(const FeatureFrame& f) const;
  void trimImuBuffer();

  EstimatorOptions options_;
  std::vector<CameraCalibration> cameras_;
  Camera master_;
  FeatureTracker tracker_;
  KeyframeSelector selector_;
  std::unique_ptr<SlidingWindow> window_;
  ImuPropagator propagator_;
  std::vector<ImuSample> imu_;  // time-ordered buffer covering the window and the latest frames
  std::deque<FeatureFrame> init_frames_;  // keyframes collected for initialization
  std::optional<Timestamp> last_image_t_;
  EstimatorStatus status_ = EstimatorStatus::kInitializing;
  int bad_reprojection_solves_ = 0;
  int resets_ = 0;
  int init_attempts_ = 0;
  std::vector<KeyframeTiming> timings_;
  OutputCallback on_keyframe_, on_imu_;
  std::function<void(Timestamp, const std::string&)> on_event_;
};

}  // namespace msvio
