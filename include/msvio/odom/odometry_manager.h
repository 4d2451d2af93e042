#pragma once
/// @file The odometry manager (thesis 4.4): the one place states become published odometry.
/// Sources of states feed it — the sliding window (the primary estimator) and, with a
/// rangefinder, the auxiliary UKF (4.3, aux/aux_estimator.h), between which the state machine
/// (4.4.1, Table 4.1, odom/odometry_fsm.h) switches (enableAux; docs/aux.md) — and it publishes
/// one stream:
///   - tracking segments: every (re-)initialization of a source opens one, a reset closes it;
///   - segment chaining (4.4.2): a new segment's level frame is aligned (yaw + translation) with
///     the odometry before it, the same 4-DOF level transform the thesis applies when it switches
///     odometry sources;
///   - coasting: after a failure the IMU keeps dead-reckoning from the last keyframe, which is
///     what the next segment is chained onto;
///   - IMU-rate publishing between keyframes (3.5.3 propagation) and keyframe-rate publishing
///     with the covariance (4.1);
///   - the IMU → body conversion of every output (odom/body_output.h);
///   - with the auxiliary estimator, the final stream at IMU rate: the active source's state
///     through its 4-DOF level transform, set at every switch so that position and yaw continue
///     the output's own motion (4.4.2), each row tagged with its source and the machine's state.
/// The manager does no locking of its own: its owner (the estimator's back-end stage) serializes
/// every call (docs/architecture.md, "Stages and one threading shell").

#include <Eigen/Core>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "msvio/aux/aux_estimator.h"
#include "msvio/aux/stillness.h"
#include "msvio/core/measurements.h"
#include "msvio/core/pose.h"
#include "msvio/imu/imu_options.h"
#include "msvio/imu/propagator.h"
#include "msvio/odom/body_output.h"
#include "msvio/odom/odometry_fsm.h"
#include "msvio/odom/odometry_options.h"
#include "msvio/odom/odometry_output.h"
#include "msvio/odom/odometry_source.h"

namespace msvio {

/// A state handed to the manager by a source: the IMU's state in the source's own world frame
/// (the current segment's level frame, 3.7.4).
struct SourceState {
  OdometrySource source = OdometrySource::kWindow;
  NavState x;
  /// Bias-corrected angular rate L_ω (ω̂ − b_ω) at x.t_ns, for the lever-arm velocity of the
  /// body output; read only when OdometryManager::needsAngularRate() [rad/s].
  Eigen::Vector3d omega_i = Eigen::Vector3d::Zero();
  /// Covariance of [δp, δθ, δv, δb_a, δb_ω] (or of its first 6 or 9 blocks) at x; empty: none.
  Eigen::MatrixXd covariance;
  /// The source's online calibration at x (keyframe states only; null: none), passed through
  /// to OdometryOutput::calibration.
  std::shared_ptr<const CalibrationOutput> calibration;
};

/// Continuity of the final stream at its source switches (4.4.2): each switch's first row
/// against the row before it extrapolated over the sample interval (p + v Δt, q ⊗ Exp(ω Δt)).
struct SourceSwitchStats {
  int switches = 0;
  double max_position_step_m = 0.0;  ///< largest |Δp| at a switch [m]
  double max_yaw_step_rad = 0.0;     ///< largest |Δψ| at a switch [rad]
};

class OdometryManager {
 public:
  using OutputCallback = std::function<void(const OdometryOutput&)>;
  using EventSink = std::function<void(Timestamp, const std::string&)>;

  /// imu: noise and intrinsics for the propagation (3.5.3) and the gyro correction (3.12);
  /// T_bi, imu_is_body: the IMU in the body frame, which the outputs are expressed in.
  OdometryManager(const OdometryOptions& options, const ImuOptions& imu, const Pose& T_bi, bool imu_is_body);

  void setKeyframeCallback(OutputCallback cb) { on_keyframe_ = std::move(cb); }
  void setImuRateCallback(OutputCallback cb) { on_imu_ = std::move(cb); }
  /// Where the manager's events go (segment chaining).
  void setEventSink(EventSink sink) { emit_ = std::move(sink); }

  // --- The IMU stream: every accepted sample, in time order. ---
  /// Propagates the published state (and the dead reckoning of a lost segment) to s; true when
  /// the published state was propagated.
  bool propagate(const ImuSample& s);
  /// The IMU-rate output at s (after propagate(s) returned `propagated`): published while
  /// `status` is kTracking and a state exists.
  void publishImuRate(const ImuSample& s, bool propagated, EstimatorStatus status);

  // --- A source's life cycle. ---
  /// A source (re-)initialized at `first`: opens a tracking segment, restarts the propagation
  /// from first.x over the samples of `imu` from its time on, and chains the segment onto the
  /// odometry before it (4.4.2; event "segment N continues the previous frame ...").
  void beginSegment(const SourceState& first, const std::vector<ImuSample>& imu);
  /// True when the outputs need SourceState::omega_i (the IMU is not the body).
  bool needsAngularRate() const { return !to_body_.identity(); }
  /// Publishes a keyframe state of the current segment with its covariance (4.1), mapped into
  /// the published frame (chaining) and the body frame.
  void publishKeyframe(SourceState kf, EstimatorStatus status);
  /// The IMU-rate output continues from x (the newest optimized state).
  void continueFrom(const NavState& x);
  /// The source lost track at t_ns: the open segment ends with `why`. imu_continuous: the IMU
  /// stream is intact, so the IMU keeps dead-reckoning from the last keyframe to anchor the next
  /// segment (a failure while already dead-reckoning keeps the older, still valid anchor).
  void endSegment(Timestamp t_ns, const std::string& why, bool imu_continuous);
  /// Dead reckoning cannot cross an IMU gap: it stops, and the next segment is chained onto the
  /// last published pose instead.
  void stopDeadReckoning() { coast_.reset(); }

  // --- The auxiliary estimator and the state machine (4.3, 4.4.1; docs/aux.md). ---
  /// Turns them on. From then on the IMU-rate output is the final stream: the state machine's
  /// active source, aligned at every switch by a 4-DOF level transform (4.4.2), every row tagged
  /// with its source and state; the keyframe output stays the primary's.
  void enableAux(const AuxiliaryOdometryOptions& options, const AuxSensors& sensors);
  bool auxEnabled() const { return aux_ != nullptr; }
  /// Without the auxiliary estimator: the range-less rest mode (docs/aux.md, "Rest without a
  /// rangefinder"). From then on the IMU-rate output is the final stream too: a held pose while
  /// the IMU is still (from the first sample), the primary while it tracks and the vehicle moves,
  /// IMU dead reckoning from the held pose in between (at most max_dead_reckoning_s); every switch
  /// 4-DOF aligned (4.4.2). The primary is never stopped (no keyframes are withheld).
  void enableRestMode(const RestModeOptions& options, const AuxOptions& reported);
  bool restModeEnabled() const { return rest_ != nullptr; }
  /// The final stream (source and state on every row) is published: auxiliary estimator or rest mode.
  bool finalStream() const { return aux_ != nullptr || rest_ != nullptr; }
  /// A rangefinder reading (IMU clock).
  void addRange(const RangeSample& s);
  /// The downward camera's tracks of one image, t_ns on the IMU clock.
  void addDownwardFeatures(const FeatureFrame& f, Timestamp t_ns);
  /// The primary takes keyframes (always without the state machine; not at rest).
  bool primaryEnabled() const { return !fsm_ || fsm_->primaryEnabled(); }
  /// A restart of the primary that the state machine ordered (entering rest, re-initialization
  /// timeout), handed out once: why.
  std::optional<std::string> takePrimaryRestart();
  const SourceSwitchStats& switchStats() const { return switch_stats_; }
  /// The auxiliary estimator's counts (none when it does not run).
  std::optional<AuxStats> auxStats() const {
    return aux_ ? std::optional<AuxStats>(aux_->stats()) : std::nullopt;
  }
  /// The state machine's state (none without it).
  std::optional<OdometryState> odometryState() const;
  const AuxEstimator* auxEstimator() const { return aux_.get(); }

  /// Tracking segments so far; the gaps between them are the times without odometry.
  const std::vector<TrackingSegment>& segments() const { return segments_; }
  /// Index of the newest segment (-1 before the first).
  int currentSegment() const { return static_cast<int>(segments_.size()) - 1; }

 private:
  /// x (IMU frame, the source's world) in the published world frame (segment chaining, 4.4.2).
  NavState chained(const NavState& x) const;
  /// An output of the chained IMU-frame state xc, in the body frame; omega_i: its corrected rate.
  OdometryOutput toOutput(const NavState& xc, const Eigen::Vector3d& omega_i, EstimatorStatus status) const;
  void chainNewSegment(const NavState& first);
  /// The final stream's row at s (with the auxiliary estimator).
  void publishFinal(const ImuSample& s, bool propagated, EstimatorStatus status);
  /// The final stream's row at s in the range-less rest mode (odom/rest_mode.cpp).
  void publishRest(const ImuSample& s, bool propagated, EstimatorStatus status);
  /// Rest mode: the rows' mean acceleration in the output frame over each half of a full
  /// stillness window is within the stillness test's reference bound (StillnessDetector::accBound).
  bool restWorldStill() const;
  /// The 4-DOF level transform that puts x (a source's state at t_ns) onto the last final-stream
  /// row carried over the interval to t_ns (4.4.2); extrapolate false (after a gap in the
  /// stream): onto the last row itself.
  Pose switchTransform(const NavState& x, Timestamp t_ns, bool extrapolate = true) const;
  /// Counts a switch to src whose first row is xo (output frame) and reports it as an event
  /// (the step against the last row carried over the interval, or itself: extrapolate false).
  void recordSwitch(OdometrySource src, const NavState& xo, const Pose& T, Timestamp t_ns, bool extrapolate = true);
  /// The primary's state now in its published frame (propagated, or dead-reckoned after a failure).
  std::optional<NavState> primaryNow(bool tracking) const;

  OdometryOptions options_;
  ImuOptions imu_;
  ImuToBody to_body_;         // IMU-frame states → published body-frame outputs
  ImuPropagator propagator_;  // the published state between keyframes (IMU rate)
  std::vector<TrackingSegment> segments_;
  // Segment chaining (4.4.2): output pose = T_chain_ · source pose. coast_ dead-reckons from the
  // last keyframe of a segment that ended in a failure; its states are in coast_chain_'s frame.
  Pose T_chain_;
  bool chained_ = false;  // T_chain_ is not the identity (outputs are transformed)
  std::optional<ImuPropagator> coast_;
  Pose coast_chain_;
  std::optional<Pose> last_output_;  // last published keyframe pose: IMU frame, output world frame
  // The auxiliary estimator, the state machine and the final stream (4.3-4.4).
  AuxiliaryOdometryOptions aux_options_;
  std::unique_ptr<AuxEstimator> aux_;
  std::optional<OdometryStateMachine> fsm_;
  std::optional<double> last_range_m_;       // latest valid reading
  bool aux_rangefinder_ = true;              // AuxSensors::rangefinder (without: the altitude as range)
  bool primary_failed_ = false;              // endSegment since the last state machine step
  std::optional<std::string> primary_restart_;
  Pose T_out_[2];                            // final stream = T_out_[source] · source pose
  std::optional<OdometrySource> published_;  // source of the last final-stream row
  NavState last_final_;                      // last final-stream row (IMU frame, output world)
  Eigen::Vector3d last_final_w_ = Eigen::Vector3d::Zero();
  SourceSwitchStats switch_stats_;
  // The range-less rest mode (odom/rest_mode.cpp).
  struct RestMode {
    RestMode(const RestModeOptions& o, const AuxOptions& r, StillnessDetector d)
        : options(o), reported(r), still(std::move(d)) {}
    RestModeOptions options;
    AuxOptions reported;  // sigma_roll_pitch_rad, yaw_random_walk of the reported covariance
    StillnessDetector still;
    OdometryState state = OdometryState::kRest;
    Eigen::Vector3d p_hold = Eigen::Vector3d::Zero();
    double yaw_hold = 0.0;
    Timestamp t_rest_ns = 0;  // when the rest began
    Timestamp t_first_ns = 0;  // the first sample
    std::optional<ImuPropagator> dead_reckoning;  // from the held pose, in the output frame
    Timestamp t_dr_ns = 0;                        // when it began
    bool has_sample = false;
    // The rows' acceleration in the output frame, R (â − b_a) + g_w, over the last stillness
    // window while moving: a rest is entered again only when its mean is ~0 (an IMU window alone
    // passes at a sway's turning point, where the speed is 0 and the acceleration largest).
    std::deque<std::pair<Timestamp, Eigen::Vector3d>> a_world;
    Eigen::Vector3d a_world_sum = Eigen::Vector3d::Zero();
  };
  std::unique_ptr<RestMode> rest_;
  OutputCallback on_keyframe_, on_imu_;
  EventSink emit_;
};

}  // namespace msvio
