#pragma once
/// @file The IMU complementary attitude filter of the auxiliary estimator (thesis 4.3.4).
///
/// Gyro integration, q_wi ← q_wi ⊗ Exp((ω̂ − b_ω) Δt), corrected towards the accelerometer's
/// gravity direction while the specific force is within acc_norm_tolerance of g (not during
/// strong accelerations): with a_w = R_wi f / |f| the measured "up" in the world frame,
/// f = â − R_wiᵀ a_lin (a_lin: an external estimate of the linear acceleration, or zero),
///   e = a_w × e3,   q_wi ← Exp(k_p Δt e) ⊗ q_wi,   b_ω ← b_ω − k_i Δt R_wiᵀ e.
/// e is horizontal, so the correction moves roll and pitch only; yaw comes from the gyro alone
/// (no magnetometer, 4.3.4) and drifts slowly. Starts level from the first sample's gravity with
/// yaw 0. The angular rate it reports is the bias-corrected gyro (4.3.4).

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "msvio/core/measurements.h"
#include "msvio/core/params.h"

namespace msvio {

struct AttitudeFilterOptions {
  double gain = 0.5;                 ///< k_p: roll/pitch correction rate towards gravity [1/s]
  double bias_gain = 0.02;           ///< k_i: gyro-bias correction rate [1/s]
  double acc_norm_tolerance = 0.05;  ///< |â| within this fraction of g to correct [-]
  /// Take the linear acceleration the caller estimates (the auxiliary UKF's velocity change)
  /// out of â before using it as gravity. A multirotor's accelerometer sees a turned thrust, so
  /// the uncompensated filter pulls roll and pitch towards level: 2.3° of pitch error during
  /// 1 m/s² on the mid-air failure flight (docs/aux.md). Not in the thesis (4.3.4).
  bool compensate_acceleration = true;

  template <class V>
  void visitFields(V& v) {
    v("gain", gain, "[1/s] complementary filter roll/pitch correction rate", Constraint::nonNegative());
    v("bias_gain", bias_gain, "[1/s] complementary filter gyro-bias correction rate", Constraint::nonNegative());
    v("acc_norm_tolerance", acc_norm_tolerance, "[-] |acc| within this fraction of g for a correction",
      Constraint::range(0.0, 1.0));
    v("compensate_acceleration", compensate_acceleration,
      "[bool] take the estimated linear acceleration out of the accelerometer before the gravity correction");
  }
};

class AttitudeFilter {
 public:
  AttitudeFilter(const AttitudeFilterOptions& options, double gravity) : options_(options), g_(gravity) {}

  /// a_lin_w: the IMU's linear acceleration in the filter's world frame (level, the filter's
  /// yaw) as estimated elsewhere [m/s²]; the gravity correction uses â − R_wiᵀ a_lin_w (with
  /// compensate_acceleration; zero: the plain filter).
  void add(const ImuSample& s, const Eigen::Vector3d& a_lin_w = Eigen::Vector3d::Zero());
  bool initialized() const { return initialized_; }
  /// Starts again at the next sample (bias kept).
  void restart() { initialized_ = false; }

  const Eigen::Quaterniond& q_wi() const { return q_; }
  const Eigen::Vector3d& gyroBias() const { return b_w_; }
  /// Bias-corrected angular rate of the last sample [rad/s].
  const Eigen::Vector3d& rate() const { return omega_; }
  Timestamp t_ns() const { return t_ns_; }
  /// ZYX Euler angles R = R_z(ψ) R_y(θ) R_x(φ) (4.35) [rad].
  double roll() const;
  double pitch() const;
  double yaw() const;

 private:
  AttitudeFilterOptions options_;
  double g_;
  bool initialized_ = false;
  Timestamp t_ns_ = 0;
  Eigen::Quaterniond q_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d b_w_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d omega_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d last_gyro_ = Eigen::Vector3d::Zero();
};

}  // namespace msvio
