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

 private:
  Eigen::Vector3d p0_;
  double yaw0_;
  double w_p_, w_yaw_;  // 1/σ
};

}  // namespace msvio
