#pragma once
/// @file The auxiliary estimator (thesis 4.3): odometry while the primary estimator cannot give
/// it — on the ground, during takeoff, after a failure.
///
/// A UKF (aux/ukf.h) on x = [z, v_n, b_a] ∈ R⁷ (4.38): altitude of the IMU above the takeoff
/// ground, velocity in the navigation frame n (level, with the IMU's heading), accelerometer bias.
/// Process model (4.40)-(4.42), driven by the IMU and the attitude filter's roll φ and pitch θ:
///   z'   = z + Δt e3ᵀ v_n
///   v_n' = v_n + Δt (R_y(θ) R_x(φ)(â − b_a − n_a) − g e3 − ψ̇ e3 × v_n),
///   ψ̇ = (ω_y sin φ + ω_z cos φ) / cos θ                                              (4.41)
///   b_a' = b_a + Δt n_b
/// with n_a, n_b ~ N(0, σ²/Δt) for the densities σ of the options (4.43)-(4.44). Corrections:
/// the rangefinder altitude z_alt = z + n_alt (4.45), aux/range_altitude.h, and the downward
/// camera's horizontal velocity z_vxy = v_n,xy + n_vxy (4.47), aux/flow_velocity.h, with the
/// noise of (4.49)-(4.50) added to the flow's own covariance.
///
/// Odometry (4.3.4): attitude from the complementary filter (aux/attitude_filter.h), yaw held
/// while clamped (rest, Table 4.1); horizontal position integrated from R_z(ψ) v_n (held while
/// clamped); z and the velocity from the UKF. The state is the IMU's, in the auxiliary frame
/// a: level, origin below the IMU at the start, yaw of the attitude filter's start. The filter
/// starts at the first accepted altitude (4.39: velocity and bias zero, or a seed velocity given
/// to restart()). Not in the thesis: while clamped (rest) and the IMU is still, a zero-velocity
/// observation v_n = 0 (σ zero_velocity_sigma_m_s) holds the altitude still on the ground, and
/// the published height is held once the filter is ready (hold_height_at_rest; the offset to
/// the UKF altitude fades out over height_release_s after the rest).

#include <Eigen/Core>
#include <deque>
#include <functional>
#include <optional>
#include <string>
#include <utility>

#include "msvio/aux/attitude_filter.h"
#include "msvio/aux/aux_options.h"
#include "msvio/aux/flow_velocity.h"
#include "msvio/aux/range_altitude.h"
#include "msvio/aux/ukf.h"
#include "msvio/core/measurements.h"
#include "msvio/core/pose.h"
#include "msvio/frontend/feature_frame.h"
#include "msvio/imu/propagator.h"

namespace msvio {

/// The sensors the auxiliary estimator uses, in the IMU frame.
struct AuxSensors {
  double gravity = 9.81;      ///< [m/s²]
  Pose T_ir;                  ///< downward rangefinder in the IMU frame
  double range_max_m = 8.0;   ///< [m]
  double range_noise_m = 0.01;
  /// Downward camera in the IMU frame; none: no flow velocity (the UKF then has the altitude only).
  /// With `depth`: the camera whose features carry depths (any orientation).
  std::optional<Pose> T_ic;
  /// The velocity from depth-aided 3D-2D correspondences of T_ic's features (7.5) instead of the
  /// planar flow (4.3.1).
  bool depth = false;
  /// A rangefinder (T_ir above) feeds addRange. Without one (depth only, 7.5) the UKF starts at the
  /// first IMU sample at the altitude where it stopped (0 at the first start: z is then the IMU's
  /// height above where it started, integrated from the depth velocity's z).
  bool rangefinder = true;
};

/// One auxiliary state (4.3.4).
struct AuxState {
  NavState x;  ///< the IMU's state in the auxiliary frame a
  /// Covariance of [δp, δθ, δv] (9 × 9): z and v from the UKF; x, y integrated from the velocity's
  /// (ignoring correlations); attitude from the options.
  Eigen::Matrix<double, 9, 9> covariance = Eigen::Matrix<double, 9, 9>::Zero();
  Eigen::Vector3d omega_i = Eigen::Vector3d::Zero();  ///< bias-corrected rate [rad/s]
};

/// Counts of what the estimator used and rejected.
struct AuxStats {
  int range_accepted = 0, range_no_return = 0, range_out_of_range = 0, range_jumps = 0, ground_steps = 0;
  int zero_velocity_updates = 0;
  int flow_accepted = 0, flow_too_few = 0, flow_not_planar = 0, flow_too_low = 0, flow_gated = 0;
  int depth_accepted = 0, depth_too_few = 0, depth_too_few_inliers = 0, depth_gated = 0;
  int starts = 0;
};

class AuxEstimator {
 public:
  using EventSink = std::function<void(Timestamp, const std::string&)>;

  AuxEstimator(const AuxOptions& options, const AuxSensors& sensors);
  void setEventSink(EventSink sink) { emit_ = std::move(sink); }

  /// Every IMU sample, in time order: attitude filter and UKF prediction (4.40).
  void addImu(const ImuSample& s);
  /// A rangefinder reading (IMU clock): altitude correction (4.45), or the filter's start.
  void addRange(const RangeSample& s);
  /// The downward camera's tracked features at IMU-clock time t_ns: velocity correction (4.47);
  /// with AuxSensors::depth the features' depths give the 3D velocity correction (7.47).
  void addFeatures(const FeatureFrame& frame, Timestamp t_ns);

  /// The UKF is running (it starts at the first accepted altitude after a (re)start).
  bool initialized() const { return ukf_.initialized(); }
  /// Initialized for ready_after_s: what the state machine's pre-states wait for.
  bool ready() const { return ukf_.initialized() && toSec(t_ns_ - t_start_ns_) >= options_.ready_after_s; }
  /// Trigger a new start (Table 4.1, pre-rest / pre-nonideal): the UKF starts again at the next
  /// accepted altitude, with velocity v_n0 (navigation frame) — e.g. the primary's, in the air.
  void restart(const Eigen::Vector3d& v_n0 = Eigen::Vector3d::Zero());
  /// Shut the UKF down (nominal, Table 4.1) until the next restart(); the attitude filter keeps
  /// running (it is cheap, and a restart then has a converged attitude).
  void stop();
  /// Rest (Table 4.1): hold horizontal position and yaw.
  void setClamped(bool clamped);
  bool clamped() const { return clamped_; }

  /// The current state (none before the UKF has started).
  std::optional<AuxState> state() const;
  const AuxStats& stats() const { return stats_; }
  /// Roll and pitch of the attitude filter [rad].
  double roll() const { return attitude_.roll(); }
  double pitch() const { return attitude_.pitch(); }

 private:
  void start(double z, Timestamp t_ns);
  /// The depth-aided velocity (7.45)-(7.48) between the previous frame and `frame`.
  void depthCorrection(const FeatureFrame& frame, Timestamp t_ns);
  /// One velocity correction (4.47, 7.47) through the UKF's gate; true when it was used.
  bool gatedVelocityUpdate(const UnscentedKalmanFilter::Measurement& h, const Eigen::VectorXd& z,
                           const Eigen::MatrixXd& R);
  /// The stillness test of the zero-velocity update: IMU window and altitude slope.
  /// imu_only: the IMU window decides alone (no altitude slope).
  bool still(bool imu_only = false) const;
  double outputYaw() const { return attitude_.yaw() + yaw_offset_; }

  AuxOptions options_;
  AuxSensors sensors_;
  AttitudeFilter attitude_;
  RangeAltitude altitude_;
  UnscentedKalmanFilter ukf_;
  Eigen::Vector3d v_seed_ = Eigen::Vector3d::Zero();
  Timestamp t_start_ns_ = 0;
  Timestamp t_ns_ = 0;  // newest IMU sample
  Eigen::Vector2d p_xy_ = Eigen::Vector2d::Zero();
  Eigen::Matrix2d P_xy_ = Eigen::Matrix2d::Zero();
  bool clamped_ = false;
  bool stopped_ = false;
  double yaw_offset_ = 0.0;  // output yaw − filter yaw (changes only while clamped)
  double yaw_hold_ = 0.0;
  // Height held at rest (AuxOptions::hold_height_at_rest): published z = z_hold_ while held, then
  // UKF z + z_offset_ with the offset fading out.
  double z_offset_ = 0.0, z_hold_ = 0.0;
  bool height_held_ = false;
  // Flow: the previous downward frame and what was known at its time.
  std::optional<FeatureFrame> prev_frame_;
  Timestamp prev_t_ns_ = 0;
  Eigen::Quaterniond q_prev_ = Eigen::Quaterniond::Identity();   // attitude at the previous frame
  Eigen::Quaterniond dq_since_ = Eigen::Quaterniond::Identity(); // gyro rotation since then, R_i0i1
  double depth_prev_ = 0.0, depth_var_prev_ = 0.0;
  bool depth_prev_valid_ = false;
  Eigen::Vector3d last_gyro_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d last_acc_ = Eigen::Vector3d::Zero();  // newest accelerometer sample (the flow's timing)
  bool have_gyro_ = false;
  std::deque<Eigen::Vector2d> recent_v_;  // (4.49)
  std::deque<Eigen::Vector3d> recent_v3_;  // (4.49) of the depth velocity, three axes
  double z_keep_ = 0.0;                    // without a rangefinder: the altitude a restart continues from
  int gated_streak_ = 0;
  std::deque<std::pair<Timestamp, Eigen::Vector3d>> recent_vn_;  // UKF velocities of the last samples
  std::deque<std::pair<Timestamp, double>> recent_z_;  // accepted altitudes of the last 0.5 s
  std::deque<std::pair<double, double>> still_;  // (|â| − g, |ω̂ − b_ω|) of the last samples
  AuxStats stats_;
  EventSink emit_;
};

}  // namespace msvio
