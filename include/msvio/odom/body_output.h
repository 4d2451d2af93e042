#pragma once
/// @file The estimator works in the IMU frame i and publishes the body frame b (the frame of
/// the dataset's extrinsics and ground truth; docs/architecture.md, "IMU frame"). With the body
/// pose in the IMU frame T_ib = T_bi⁻¹ = (R_ib, p_ib) and the bias-corrected angular rate
/// ω_i = L_ω (ω̂ − b_ω) (3.12):
///   R_wb = R_wi R_ib,   p_wb = p_wi + R_wi p_ib,   v_wb = v_wi + R_wi (ω_i × p_ib)
/// (rigid-body velocity of the lever arm; no angular acceleration is needed because the IMU
/// measures at its own origin). Biases stay the IMU's: they are properties of the sensor.
/// Covariance of [δp, δθ, δv, δb_a, δb_ω] (δp, δv world, δθ right perturbation, 4.1), first order:
///   δp_b = δp − R_wi [p_ib]× δθ,  δθ_b = R_ib^T δθ,
///   δv_b = δv − R_wi [ω_i × p_ib]× δθ + R_wi [p_ib]× L_ω δb_ω.

#include <Eigen/Core>

#include "msvio/core/pose.h"
#include "msvio/imu/propagator.h"

namespace msvio {

class ImuToBody {
 public:
  ImuToBody() = default;
  /// T_bi: the IMU pose in the body frame; L_w: the gyroscope intrinsics (3.9).
  ImuToBody(const Pose& T_bi, const Eigen::Matrix3d& L_w, bool identity);

  /// True when the IMU is the body frame: apply() and covariance() return their input unchanged.
  bool identity() const { return identity_; }
  /// Body-frame state of the IMU-frame state x; omega_i: bias-corrected rate L_ω (ω̂ − b_ω) [rad/s].
  NavState apply(const NavState& x, const Eigen::Vector3d& omega_i) const;
  /// ∂(body tangent)/∂(IMU tangent) of [δp, δθ, δv, δb_a, δb_ω] at x (15×15).
  Eigen::Matrix<double, 15, 15> jacobian(const NavState& x, const Eigen::Vector3d& omega_i) const;
  /// J cov Jᵀ for a covariance of the first n ∈ {6, 9, 15} of those blocks (other n: unchanged).
  Eigen::MatrixXd covariance(const Eigen::MatrixXd& cov, const NavState& x, const Eigen::Vector3d& omega_i) const;

 private:
  Pose T_ib_;
  Eigen::Matrix3d L_w_ = Eigen::Matrix3d::Identity();
  bool identity_ = true;
};

}  // namespace msvio
