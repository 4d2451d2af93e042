#pragma once
/// @file Anchored-bearing landmark: the inverse-depth factor (3.131-3.164) with the anchor
/// observation as a measurement instead of a constant (not in the thesis; docs/backend.md,
/// "Consistency").
///
/// The thesis' landmark is one inverse depth ρ along the anchor observation h_i (3.136): the
/// anchor's pixel noise is then treated as zero, yet it enters every residual of the trail. Those
/// residuals share one error and are weighted as if independent, so the window claims more
/// information than the observations hold — the more so the longer the trail (up to the number of
/// observers for the anchor keyframe's pose relative to the others). Measured on the oracle
/// simulator flights: with noise-free anchors the latest-state NEES falls from 3.2-41 to 2.4-5.6
/// (position + yaw, 4 DOF) and ATE improves by a third, so the anchor noise is the overconfidence.
///
/// Here the landmark is λ = [x, y, ρ]: a point [x, y, 1] on the anchor camera's normalized plane
/// and its inverse depth, p_ci = [x, y, 1] / ρ; the anchor observation is a residual of its own,
///   r_anchor = S ([x, y] − h_i)                                            (AnchorObservationFactor)
/// and every other observation the reprojection of (3.137)-(3.142) with h_i replaced by [x, y, 1]
///   r_j = S (z(a(λ, T_i, T_j)) − z_j)                                    (AnchoredReprojectionFactor)
/// Both with the same Cauchy loss. This is the exact likelihood of all observations of the trail
/// (no observation is special), a 3-D landmark block in the Schur complement instead of a 1-D one.
/// With [x, y] held at h_i it reduces to the thesis' factor (ReprojectionFactor).
///
/// Parameter blocks of AnchoredReprojectionFactor: 0: pose_i (7), 1: pose_j (7), 2: λ (3).
/// ∂a/∂λ = R_cj,b R_j^T R_i R_b,ci ∂p_ci/∂λ with ∂p_ci/∂λ = [[1/ρ, 0, −x/ρ²], [0, 1/ρ, −y/ρ²], [0, 0, −1/ρ²]].

#include <Eigen/Core>
#include <ceres/sized_cost_function.h>

#include "msvio/core/pose.h"

namespace msvio {

class AnchoredReprojectionFactor : public ceres::SizedCostFunction<2, 7, 7, 3> {
 public:
  /// z_j: normalized-plane observation in camera c_j of keyframe j; T_b_ci, T_b_cj: extrinsics of
  /// the anchor and observing cameras; sqrt_info: 2×2 weight (normalizedPlaneSqrtInfo()).
  AnchoredReprojectionFactor(const Eigen::Vector2d& z_j, const Pose& T_b_ci, const Pose& T_b_cj,
                             const Eigen::Matrix2d& sqrt_info);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Eigen::Vector2d z_j_;
  Eigen::Matrix3d R_b_ci_, R_b_cj_;
  Eigen::Vector3d p_b_ci_, p_b_cj_;
  Eigen::Matrix2d sqrt_info_;
};

/// The anchor observation h_i of an anchored-bearing landmark: r = S ([x, y] − h_i). Block: λ (3).
class AnchorObservationFactor : public ceres::SizedCostFunction<2, 3> {
 public:
  AnchorObservationFactor(const Eigen::Vector2d& h_i, const Eigen::Matrix2d& sqrt_info)
      : h_i_(h_i), sqrt_info_(sqrt_info) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Eigen::Vector2d h_i_;
  Eigen::Matrix2d sqrt_info_;
};

/// The same landmark seen by another camera c2 of the anchor keyframe (synchronized stereo, 5.1.1):
///   a = R_c2,b (R_b,c1 p_c1(λ) + p_b,c1 − p_b,c2),  r = S (z(a) − z_2).      Block: λ (3).
/// The keyframe pose cancels (both cameras are on the same body at the same instant), so the
/// residual constrains the landmark alone — its depth through the baseline. The anchored-bearing
/// twin of ReprojectionFactorSameFrame; ∂r/∂λ = S ∂z/∂a R_c2,c1 ∂p_c1/∂λ (∂p/∂λ as above).
class AnchoredSameFrameFactor : public ceres::SizedCostFunction<2, 3> {
 public:
  AnchoredSameFrameFactor(const Eigen::Vector2d& z_2, const Pose& T_b_c1, const Pose& T_b_c2,
                          const Eigen::Matrix2d& sqrt_info);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Eigen::Vector2d z_2_;
  Eigen::Matrix3d R_c2c1_;
  Eigen::Vector3d p_c2c1_;  // c1's centre in c2
  Eigen::Matrix2d sqrt_info_;
};

}  // namespace msvio
