#pragma once
/// @file Interpolated reprojection factor (thesis App. F): a secondary camera's observation made
/// between two master keyframes, at the pose interpolated between theirs.
///
/// The pose-interpolation strategy of 5.1.2 keeps motion states at the master camera's keyframes
/// only and assumes constant linear and angular velocity between two of them. An observation
/// stamped t (offset-compensated, IMU clock) is taken at the pose
///   λ = (t − t_a) / (t_b − t_a)                                   (F.5)
///   p(t) = (1 − λ) p_a + λ p_b                                    (F.7)
///   R(t) = Exp(λ Log(R_b R_aᵀ)) R_a = R_a Exp(λ φ),  φ = Log(R_aᵀ R_b)   (F.8)
/// of the window keyframes a, b that bracket t (F.3-F.4; outside the window's time span the two
/// nearest, i.e. λ < 0 or λ > 1 extrapolates). Both the trail's anchor observation and the
/// observing one may be interpolated (F.16), so the residual (3.136)-(3.142) depends on up to four
/// keyframe poses; blocks shared by the anchor and the observer appear once (F.16's remark on
/// i_b = j_a), so the factor has 1-4 pose blocks.
///
/// Jacobians (F.17-F.25) by the chain rule through the interpolated pose, with this project's
/// right perturbations R ← R Exp(δθ), p ← p + δp (manifold.h):
///   ∂p(t)/∂p_a = (1 − λ) I,  ∂p(t)/∂p_b = λ I
///   ∂δθ(t)/∂δθ_b = λ J_r(λφ) J_r⁻¹(φ)
///   ∂δθ(t)/∂δθ_a = Exp(λφ)ᵀ − λ J_r(λφ) J_l⁻¹(φ),  J_l⁻¹(φ) = J_r⁻¹(−φ)
/// (the thesis writes them for left perturbations of q in F.4.2-F.4.3; the content is the same).
/// The time-offset Jacobians (F.26-F.27) are not built: the online time offset is not estimated
/// together with secondary cameras (EstimatorOptions::validate).
///
/// Landmark block: the inverse depth ρ along the fixed anchor bearing h_i (3.136, dimension 1) or
/// the anchored bearing λ = [x, y, ρ] (anchored_reprojection_factor.h, dimension 3).

#include <Eigen/Core>
#include <ceres/cost_function.h>

#include "msvio/core/pose.h"

namespace msvio {

/// Where an observation's body pose comes from: the factor's pose blocks `a` and `b` and λ (F.5);
/// a == b: that block's pose itself (λ unused).
struct PoseInterpolation {
  int a = 0;
  int b = 0;
  double lambda = 0.0;
  bool interpolated() const { return a != b; }
};

/// p(t), R(t) of (F.7)-(F.8) from two [p, q] blocks (7 values each).
Pose interpolatePose(const double* pose_a, const double* pose_b, double lambda);

class InterpolatedReprojectionFactor : public ceres::CostFunction {
 public:
  /// num_poses (1..4) pose blocks [p, q] (7), then the landmark block (landmark_dim 1: ρ along
  /// h_i; 3: [x, y, ρ], h_i unused). anchor, observer: the two observations' poses; z_j: the
  /// observation in camera c_j (normalized plane); T_b_ci, T_b_cj: the anchor and observing
  /// cameras' extrinsics; sqrt_info: 2×2 weight (normalizedPlaneSqrtInfo()).
  InterpolatedReprojectionFactor(int num_poses, const PoseInterpolation& anchor, const PoseInterpolation& observer,
                                 int landmark_dim, const Eigen::Vector2d& h_i, const Eigen::Vector2d& z_j,
                                 const Pose& T_b_ci, const Pose& T_b_cj, const Eigen::Matrix2d& sqrt_info);

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

  static constexpr int kMaxPoses = 4;

 private:
  int num_poses_;
  PoseInterpolation anchor_, observer_;
  int landmark_dim_;
  Eigen::Vector3d h_i_;
  Eigen::Vector2d z_j_;
  Eigen::Matrix3d R_b_ci_, R_b_cj_;
  Eigen::Vector3d p_b_ci_, p_b_cj_;
  Eigen::Matrix2d sqrt_info_;
};

}  // namespace msvio
