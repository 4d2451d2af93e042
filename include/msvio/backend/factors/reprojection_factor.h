#pragma once
/// @file Inverse-depth reprojection factor (thesis 3.4, 3.131-3.164).
///
/// A feature is anchored in the camera c_i of its first keyframe i by its observation h_i =
/// [x_i, y_i, 1] on the normalized plane and inverse depth ρ (3.136). It is observed in camera c_j
/// of keyframe j at z_j (normalized plane). Frames:
///   p_ci = h_i / ρ                       (3.136)
///   p_bi = R_b,ci p_ci + p_b,ci          (3.137)
///   p_w  = R_i p_bi + p_i                (3.138)
///   p_bj = R_j^T (p_w − p_j)             (3.139)
///   a    = p_cj = R_b,cj^T (p_bj − p_b,cj)   (3.140-3.141)
///   r    = S (z(a) − z_j),  z(a) = [a_x/a_z, a_y/a_z]   (3.131, 3.142; prediction − observation)
/// The anchor and observing cameras may differ (multi-camera rigs); for the thesis' single camera
/// both extrinsics are the same T_bc. Extrinsics are fixed data here; the geometry lives in
/// reprojectInverseDepth() so that an extrinsic-parameter variant only adds Jacobian columns.
/// Weighting: isotropic pixel noise σ_px becomes S = diag(f_x, f_y) / σ_px on the normalized plane.
/// Robust loss: Cauchy λ(s) = log(1 + s) (3.171), i.e. ceres::CauchyLoss(1.0) on the whitened
/// residual — the loss bends at about 1 σ; see makeReprojectionLoss().
/// Parameter blocks: 0: pose_i (7), 1: pose_j (7), 2: ρ (1) [1/m]. Jacobians (3.143)-(3.164) are
/// exact; quaternion columns are ambient, J_t · 4 P(q)^T (manifold.h).

#include <Eigen/Core>
#include <ceres/loss_function.h>
#include <ceres/sized_cost_function.h>

#include "msvio/core/pose.h"

namespace msvio {

/// Square-root information of isotropic pixel noise σ_px [px] on the normalized plane.
inline Eigen::Matrix2d normalizedPlaneSqrtInfo(double sigma_px, double fx, double fy) {
  return Eigen::Vector2d(fx / sigma_px, fy / sigma_px).asDiagonal();
}

/// Cauchy loss of (3.171) with scale `scale` in whitened units (1.0 = the thesis' log(1 + s)).
/// The caller (problem build) passes it to AddResidualBlock; Ceres takes ownership.
inline ceres::LossFunction* makeReprojectionLoss(double scale = 1.0) { return new ceres::CauchyLoss(scale); }

/// Intermediate quantities of the reprojection geometry (3.136)-(3.141).
/// Depth below which the projection (3.131) is treated as a numerical failure [m].
constexpr double kMinProjectionDepth = 1e-9;

/// dz/da of z = [a_x / a_z, a_y / a_z] (3.144).
inline Eigen::Matrix<double, 2, 3> projectionJacobian(const Eigen::Vector3d& a) {
  const double iz = 1.0 / a.z();
  Eigen::Matrix<double, 2, 3> J;
  J << iz, 0.0, -a.x() * iz * iz, 0.0, iz, -a.y() * iz * iz;
  return J;
}

struct ReprojectionGeometry {
  Eigen::Vector3d p_bi;  ///< feature in body frame i [m]
  Eigen::Vector3d p_w;   ///< feature in the world [m]
  Eigen::Vector3d p_bj;  ///< feature in body frame j [m]
  Eigen::Vector3d a;     ///< feature in camera c_j [m]
};

/// The reprojection (3.136)-(3.142) of p_ci = h / ρ and its Jacobians, shared by ReprojectionFactor
/// and AnchoredReprojectionFactor. pose_i, pose_j: [p, q] blocks (7). Writes the 2-D residual;
/// pose_jacobians (may be null, entries may be null): ambient 2×7 row-major Jacobians of the two
/// poses; J_pci (may be null): ∂r/∂p_ci. Returns false when ρ or the depth in camera j vanishes.
bool evaluateReprojection(const Eigen::Vector3d& h, double rho, const double* pose_i, const double* pose_j,
                          const Eigen::Matrix3d& R_b_ci, const Eigen::Vector3d& p_b_ci, const Eigen::Matrix3d& R_b_cj,
                          const Eigen::Vector3d& p_b_cj, const Eigen::Vector2d& z_j, const Eigen::Matrix2d& sqrt_info,
                          double* residuals, double* const* pose_jacobians, Eigen::Matrix<double, 2, 3>* J_pci);

class ReprojectionFactor : public ceres::SizedCostFunction<2, 7, 7, 1> {
 public:
  /// h_i, z_j: normalized-plane observations in the anchor camera (keyframe i) and the observing
  /// camera (keyframe j); T_b_ci, T_b_cj: the cameras' extrinsics; sqrt_info: 2×2 weight.
  ReprojectionFactor(const Eigen::Vector2d& h_i, const Eigen::Vector2d& z_j, const Pose& T_b_ci,
                     const Pose& T_b_cj, const Eigen::Matrix2d& sqrt_info);

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

  const Eigen::Vector3d& anchorBearing() const { return h_i_; }

 private:
  Eigen::Vector3d h_i_;
  Eigen::Vector2d z_j_;
  Eigen::Matrix3d R_b_ci_, R_b_cj_;
  Eigen::Vector3d p_b_ci_, p_b_cj_;
  Eigen::Matrix2d sqrt_info_;
};

/// The same feature seen by another camera of the anchor keyframe (stereo / multi-camera):
///   a = R_b,c2^T (R_b,c1 h_i / ρ + p_b,c1 − p_b,c2),  r = S (z(a) − z_2).   One block: ρ (1).
class ReprojectionFactorSameFrame : public ceres::SizedCostFunction<2, 1> {
 public:
  ReprojectionFactorSameFrame(const Eigen::Vector2d& h_i, const Eigen::Vector2d& z_2, const Pose& T_b_c1,
                              const Pose& T_b_c2, const Eigen::Matrix2d& sqrt_info);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Eigen::Vector3d d_;  // R_c2b R_b,c1 h_i: a = d / ρ + e
  Eigen::Vector3d e_;  // R_c2b (p_b,c1 − p_b,c2)
  Eigen::Vector2d z_2_;
  Eigen::Matrix2d sqrt_info_;
};

}  // namespace msvio
