#pragma once
/// @file Gauge prior on the first window position and yaw (thesis 4.2.3, 4.1-4.28).
///
/// Residual (4), weighted by Σ_prior^-1/2 = diag(1/σ_p, 1/σ_p, 1/σ_p, 1/σ_ψ) (4.3-4.4):
///   r = [ p − p_0 ;  wrap(yaw(q) − yaw(q_0)) ]       (4.7), yaw = atan2(R_10, R_00) (A.40)
/// Parameter block: pose [p (3), q (4: x y z w)] with the right perturbation q ⊗ Exp(δθ) (4.9).
/// Jacobian (4.10)-(4.12), and for the yaw row, exactly (the thesis' 4.23-4.28 expand the same
/// derivative through quaternion components): with R(q Exp(δθ)) ≈ R (I + [δθ]×),
///   ∂R_10/∂δθ = [0, −R_12, R_11],  ∂R_00/∂δθ = [0, −R_02, R_01],
///   ∂ψ/∂δθ = (R_00 ∂R_10 − R_10 ∂R_00) / (R_00² + R_10²).
/// Quaternion columns are ambient, J_t · 4 P(q)^T (manifold.h).
///
/// GaugeYaw::kHeading replaces the yaw row by the heading of q relative to q_0 about the world
/// vertical: with N = R R_0ᵀ (R = N R_0),
///   ψ = atan2(N_10 − N_01, N_00 + N_11)   (the turn about e_z that best takes R_0 to R),
///   ∂N/∂δθ_j = R [e_j]× R_0ᵀ,  ∂ψ/∂δθ = (n₂ ∂n₁ − n₁ ∂n₂) / (n₁² + n₂²),
/// n₁ = N_10 − N_01, n₂ = N_00 + N_11; near q_0, ∂ψ/∂δθ = e_zᵀ R (the world-z part of the turn).
/// For a level body this equals the ZYX difference to first order; for an x-up IMU the ZYX yaw
/// mixes the tilt in, and pinning it ties the heading to the tilt estimate. GaugeYaw::kAuto (the
/// default) keeps the thesis' ZYX yaw when the gauge pose's body z axis is within 45° of the
/// vertical (R_0,22 ≥ cos 45°: a level-mounted IMU) and takes the heading otherwise.

#include <Eigen/Core>
#include <ceres/sized_cost_function.h>

#include "msvio/backend/factors/gauge_prior_options.h"
#include "msvio/core/pose.h"

namespace msvio {

class GaugePriorFactor : public ceres::SizedCostFunction<4, 7> {
 public:
  /// Prior at the pose (p_0, q_0), usually the first window pose's initial value.
  GaugePriorFactor(const Pose& pose0, const GaugePriorOptions& options);

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  /// The yaw row in use (kAuto resolved at construction).
  GaugeYaw yawKind() const { return yaw_kind_; }

 private:
  Eigen::Vector3d p0_;
  Eigen::Matrix3d R0_;
  GaugeYaw yaw_kind_;
  double yaw0_;
  double w_p_, w_yaw_;  // 1/σ
};

}  // namespace msvio
