#pragma once
/// @file Per-trail information about the upcoming window's keyframe positions (thesis 6.1.3).
///
/// For a candidate landmark l (world frame) and the predicted body poses (R_k, p_k) of the n
/// keyframes of the upcoming window, each keyframe k that sees l (in front of camera c, inside its
/// image) contributes the linear measurement model of (6.15)-(6.17): the predicted unit bearing
/// u_kl is held fixed and
///   r_k = B_k (R_k R_bc)ᵀ (l − (p_k + R_k p_bc)),  ∂r_k/∂p_k = −B_k (R_k R_bc)ᵀ = F_k,  ∂r_k/∂l = −F_k,
/// where the rows of B_k (2×3) are an orthonormal basis of u_kl⊥, so B_kᵀB_k = [u]×ᵀ[u]× and the
/// information F_kᵀF_k is exactly the thesis' [u]×-form (6.16). Stacking the visible keyframes gives
/// z = F p_{1:n} + E l (6.18)-(6.19); the joint information is (6.20) and the landmark is eliminated
/// by the Schur complement (6.21):
///   Λ_l = FᵀF − FᵀE (EᵀE)⁻¹ EᵀF = Fᵀ N Nᵀ F,  N an orthonormal basis of range(E)⊥,
/// so Λ_l = U Uᵀ with U = Fᵀ N (3n × (2m − 3), m = visible keyframes): the low-rank factor that the
/// log-determinant updates consume (logdet_greedy.h). Our one refinement of (6.20): with
/// `weight_by_distance` each r_k is whitened by 1/(σ_θ d_k) (σ_θ = pixel σ / focal length, d_k the
/// predicted distance), the information of a bearing measured with pixel noise; the thesis' model
/// weights every keyframe by 1 whatever the landmark's distance.

#include <Eigen/Core>
#include <vector>

#include "msvio/core/pose.h"

namespace msvio::selection {

/// What the prediction of one camera needs: intrinsics for the field-of-view test (pinhole,
/// distortion ignored), its extrinsic T_bc and the bearing noise.
struct PredictionCamera {
  int width = 752, height = 480;                                  ///< [px]
  double fx = 458.654, fy = 457.296, cx = 367.215, cy = 248.375;  ///< [px]
  Pose T_bc;                                                      ///< camera pose in the body frame
  double sigma_bearing_rad = 2e-3;                                ///< σ_θ of one observation [rad]
  double min_depth_m = 0.1;                                       ///< nearer (or behind) is not seen [m]
};

/// Options of the per-trail information (TrailSelectionOptions holds the configured values).
struct InformationOptions {
  bool weight_by_distance = true;  ///< whiten by 1/(σ_θ d) (see the file comment); false: (6.20)
};

/// Λ_l = U Uᵀ over the 3n positions of the upcoming window (6.21), ordered latest first,
/// [p_n; …; p_1]: a trail seen now that leaves the view after keyframe j has its first 3(n − j)
/// rows zero, which the log-determinant updates skip (logdet_greedy.h). U has no columns when
/// fewer than two keyframes see the landmark or their rays do not fix it (Λ_l = 0).
struct TrailInformation {
  Eigen::MatrixXd U;          ///< 3n × k, k = 2m − 3
  int visible_keyframes = 0;  ///< m: predicted keyframes that see the landmark
  int first_row = 0;          ///< rows of U before this one are zero
  Eigen::MatrixXd lambda() const { return U * U.transpose(); }
  /// Row block of future keyframe k (0 = the first after now) in U and Λ: 3 (n − 1 − k).
  static int rowOf(int k, int n) { return 3 * (n - 1 - k); }
};

/// One predicted observation: the 2-row bearing residual's Jacobian F_k = ∂r_k/∂p_k (= −∂r_k/∂l),
/// whitened (6.15)-(6.17). False when keyframe pose T_wb does not see p_w.
bool predictObservation(const Pose& T_wb, const PredictionCamera& cam, const Eigen::Vector3d& p_w,
                        const InformationOptions& options, Eigen::Matrix<double, 2, 3>* F);

/// The residual r_k(p_k, l) of (6.15) with the bearing u (unit, camera frame) held fixed, whitened
/// by `scale`; B is the tangent basis of u used by predictObservation. For the Jacobian tests.
Eigen::Vector2d bearingResidual(const Eigen::Matrix3d& R_wb, const Eigen::Vector3d& p_wb,
                                const PredictionCamera& cam, const Eigen::Vector3d& u, double scale,
                                const Eigen::Vector3d& p_w);

/// Orthonormal rows spanning u⊥ (u unit), a continuous choice away from u = ±z.
Eigen::Matrix<double, 2, 3> tangentBasis(const Eigen::Vector3d& u);

/// Λ_l of landmark p_w seen from camera `cam` over the predicted body poses T_wb (6.15)-(6.21).
TrailInformation trailInformation(const std::vector<Pose>& T_wb, const PredictionCamera& cam,
                                  const Eigen::Vector3d& p_w, const InformationOptions& options);

}  // namespace msvio::selection
