#pragma once
/// @file IMU preintegration factor between keyframes i and j (thesis 3.3, 3.82-3.130).
///
/// Parameter blocks (see docs/backend.md, "State layout"):
///   0: pose_i  [p_i (3), q_i (4: x y z w)]   PoseManifold (7 → 6)
///   1: speed_bias_i [v_i (3), b_a,i (3), b_ω,i (3)]   Euclidean (9)
///   2: pose_j, 3: speed_bias_j   as above.
/// Residual (15), prediction − observation, in the order of the preintegration error state:
///   r_α  = R_i^T (p_j − p_i − v_i ΔT − ½ g ΔT²) − α′(b_a,i, b_ω,i)    (3.82)
///   r_β  = R_i^T (v_j − v_i − g ΔT) − β′(b_a,i, b_ω,i)               (3.83)
///   r_θ  = Log(γ′(b_ω,i)^-1 ⊗ q_i^-1 ⊗ q_j)                          (3.84)
///   r_ba = b_a,j − b_a,i                                             (3.85)
///   r_bω = b_ω,j − b_ω,i      (3.86 with its typo b_a,i corrected)
/// with the first-order bias-corrected deltas α′, β′, γ′ (3.77)-(3.79).
/// Weighting: r_w = S r with S = L_P^-1, P = L_P L_P^T the preintegration covariance (3.64), so
/// S^T S = P^-1 (the square-root information of 3.172-3.173).
/// Jacobians (3.89)-(3.130), taken EXACTLY: J_r^-1(r_θ) instead of I + ½[r_θ]× (3.127) and
/// ∂r_θ/∂b_ω,i = −J_r^-1(r_θ) M^T J_r(−J_θbω δb_ω) J_θbω with M = γ̄^T R_i^T R_j, which reduces to
/// (3.129) to first order. Quaternion columns are reported as ambient Jacobians J_t · 4 P(q)^T
/// (manifold.h), so that Ceres' J_ambient · PlusJacobian equals the tangent Jacobian J_t.
/// IMU intrinsics (App. B.3), an optional fifth block shared by every IMU factor of the window:
///  - acc_scale: s (3), L_a' = (I + diag(s)) L_a; α + J_αs s, β + J_βs s (exact, linear in s);
///  - full: x = [δl_a (6); δl_ω (9)], the correction of the nominal intrinsics (B.52-B.53). With
///    δl = x − x̄ (x̄: the correction the preintegration was integrated at, B.86-B.87) the deltas
///    are (B.88)-(B.90): α′ + J_αl δl, β′ + J_βl δl, γ′ = γ̄ Exp(J_θbω δb_ω + J_θl δl), and
///    ∂r_α/∂x = −J_αl, ∂r_β/∂x = −J_βl (B.93-B.96), ∂r_θ/∂x = −J_r⁻¹(r_θ) Mᵀ J_r(−φ) J_θl with
///    φ = J_θbω δb_ω + J_θl δl, which reduces to (B.97) to first order.

#include <memory>

#include <Eigen/Core>
#include <ceres/sized_cost_function.h>

#include "msvio/backend/factors/calibration_prior_options.h"
#include "msvio/core/status.h"
#include "msvio/imu/preintegrator.h"
#include "msvio/sensors/imu_intrinsics.h"

namespace msvio {

/// Parameter blocks: pose_i (7), speed/bias_i (9), pose_j (7), speed/bias_j (9) and, with
/// `intrinsics` other than none, the intrinsics block: the accelerometer scale correction s (3,
/// Preintegrator::accScaleJacobian) or the full correction x (15, Preintegrator::intrinsicsJacobian).
class ImuFactor : public ceres::CostFunction {
 public:
  /// Copies what it needs from `pre` (deltas, bias and intrinsics Jacobians, linearization biases,
  /// ΔT) and the square-root information of its covariance. `linearization_correction` (full only):
  /// the correction x̄ of the nominal intrinsics at which `pre` was integrated
  /// (intrinsicsCorrection(pre's L_a, L_ω, nominal)). Fails if the covariance is not positive
  /// definite (e.g. no samples). Re-propagating `pre` later requires building a new factor.
  static Result<std::unique_ptr<ImuFactor>> create(
      const Preintegrator& pre, const Eigen::Vector3d& g_w,
      ImuIntrinsicsEstimation intrinsics = ImuIntrinsicsEstimation::kNone,
      const ImuIntrinsicsVector& linearization_correction = ImuIntrinsicsVector::Zero());

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

  /// Unweighted residual (3.87) at the given blocks (for tests and diagnostics).
  Eigen::Matrix<double, 15, 1> unweightedResidual(double const* const* parameters) const;

  const Matrix15d& sqrtInformation() const { return sqrt_info_; }
  double deltaT() const { return dt_; }

 private:
  ImuFactor() = default;
  /// ∂r_θ/∂φ of r_θ = Log(Exp(−φ) γ̄ᵀ R_iᵀ R_j), φ the rotation correction of (3.79) / (B.90).
  Eigen::Matrix3d dThetaDPhi(const Eigen::Matrix3d& Jr_inv, const Eigen::Matrix3d& RjT_Ri,
                             const Eigen::Vector3d& phi) const;

  ImuDelta delta_;
  Preintegrator::BiasJacobian J_bias_;
  Eigen::Matrix<double, 6, 3> J_scale_ = Eigen::Matrix<double, 6, 3>::Zero();
  Preintegrator::IntrinsicsJacobian J_intrinsics_ = Preintegrator::IntrinsicsJacobian::Zero();
  ImuIntrinsicsVector x_lin_ = ImuIntrinsicsVector::Zero();  // x̄ (B.86-B.87)
  ImuIntrinsicsEstimation intrinsics_ = ImuIntrinsicsEstimation::kNone;
  Eigen::Vector3d b_a_lin_, b_w_lin_;
  Eigen::Vector3d g_w_;
  double dt_ = 0.0;
  Matrix15d sqrt_info_;
};

}  // namespace msvio
