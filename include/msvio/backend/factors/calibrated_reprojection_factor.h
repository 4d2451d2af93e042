#pragma once
/// @file Reprojection of an anchored-bearing landmark with the camera's calibration as parameter
/// blocks (thesis App. E): the camera–IMU extrinsic T_ic (E.1) and the camera–IMU time offset d
/// (E.2, the method of Qin et al.).
///
/// Both keyframes observe the landmark with the same camera (a trail belongs to one camera), so
/// one extrinsic T_ic = [p_c, q_c] enters the anchor and the observer side (E.2):
///   a = R_cᵀ (R_jᵀ (R_i (R_c p_ci + p_c) + p_i − p_j) − p_c),   p_ci = [x, y, 1] / ρ.
/// Time offset (E.17): t_imu = t_cam + d. Keyframe j's state sits at the time fixed with the
/// estimate d_j it had when the keyframe was made (E.2.6 step 5); an observation taken at
/// t_cam + d is moved to that time along its normalized-plane velocity v_j (E.16, E.18-E.20):
///   z_j(d) = z_j − (d − d_j) v_j
///   r = S (π(a) − z_j(d))                                                         (E.22)
/// Jacobians (tangent; right perturbation as everywhere in the window, manifold.h):
///   ∂a/∂p_c = R_cᵀ (R_jᵀ R_i − I)                                                 (E.1)
///   ∂a/∂δθ_c = [a]× − M [p_ci]×,  M = R_cᵀ R_jᵀ R_i R_c    (E.2-E.15, written with right
///                                                          perturbation R_c Exp(δθ_c))
///   ∂r/∂d = S v_j                                             (E.24, anchored bearing: the
///                                                          anchor side is its own residual)
/// The anchor observation moves the same way: TimeShiftedAnchorFactor,
///   r = S ([x, y] − (h_i − (d − d_i) v_i)),   ∂r/∂d = S v_i                         (E.19)
/// With neither block the residual is AnchoredReprojectionFactor's.

#include <Eigen/Core>
#include <ceres/cost_function.h>
#include <ceres/sized_cost_function.h>

#include "msvio/core/pose.h"

namespace msvio {

/// Which calibration parameters a camera's residuals carry as blocks (the rest stays constant).
struct CalibrationBlocks {
  bool extrinsic = false;    ///< T_ic [p (3), q (4)], pose manifold
  bool time_offset = false;  ///< d [s], 1 value
  bool any() const { return extrinsic || time_offset; }
};

/// Parameter blocks: 0: pose_i (7), 1: pose_j (7), 2: λ = [x, y, ρ] (3), then T_ic (7) if
/// blocks.extrinsic, then d (1) if blocks.time_offset.
class CalibratedReprojectionFactor : public ceres::CostFunction {
 public:
  /// z_j, v_j: the observation in keyframe j and its normalized-plane velocity [1/s]; d_j: the
  /// time offset estimate keyframe j was made with [s]; T_ic: the extrinsic used when it is not a
  /// block; sqrt_info: 2×2 weight (normalizedPlaneSqrtInfo()).
  CalibratedReprojectionFactor(const Eigen::Vector2d& z_j, const Eigen::Vector2d& v_j, double d_j,
                               const Pose& T_ic, const Eigen::Matrix2d& sqrt_info, CalibrationBlocks blocks);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Eigen::Vector2d z_j_, v_j_;
  double d_j_;
  double T_ic_[7];  // constant extrinsic [p, q] (used when it is not a block)
  Eigen::Matrix2d sqrt_info_;
  CalibrationBlocks blocks_;
};

/// The anchor observation with the time offset as a block: r = S ([x, y] − (h_i − (d − d_i) v_i)).
/// Blocks: λ (3), d (1).
class TimeShiftedAnchorFactor : public ceres::SizedCostFunction<2, 3, 1> {
 public:
  TimeShiftedAnchorFactor(const Eigen::Vector2d& h_i, const Eigen::Vector2d& v_i, double d_i,
                          const Eigen::Matrix2d& sqrt_info)
      : h_i_(h_i), v_i_(v_i), d_i_(d_i), sqrt_info_(sqrt_info) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Eigen::Vector2d h_i_, v_i_;
  double d_i_;
  Eigen::Matrix2d sqrt_info_;
};

}  // namespace msvio
