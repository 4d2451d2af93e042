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
///
/// Pose states (InformationOptions::pose, `information_states: pose`): the state of keyframe k is
/// then (p_k, θ_k), R_k ← R_k Exp(θ_k) (body-frame error, as the window's q ⊗ Exp(δθ)), and
///   ∂r_k/∂θ_k = s B_k R_bcᵀ [y_k]×,  y_k = R_kᵀ (l − p_k) (the landmark in the body frame),
/// the same residual with the rotation free: a far landmark, whose positional information is
/// ~1/d², still carries ~1/σ_θ² about the relative attitude of the keyframes that see it. The
/// landmark is eliminated as before (E is unchanged: −F_k^p), so Λ_l is 6n × 6n with U of 2m − 3
/// columns.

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
  /// Also form the low-rank factor U of Λ_l (6.21). The greedy needs only the per-keyframe blocks
  /// (TrailInformation::F, the structured gain of logdet_greedy.h); U is for the rank-k form and tests.
  bool low_rank_factor = true;
  /// Score the attitudes too: each keyframe's state is (p_k, θ_k) (see the file comment); false:
  /// the positions only (6.15-6.21).
  bool pose = false;
};

/// Λ_l = U Uᵀ over the 3n positions of the scored keyframes (6.21: the upcoming window, optionally
/// preceded by the current window's, see trailInformation), ordered latest first,
/// [p_n; …; p_1]: a trail seen now that leaves the view after keyframe j has its first 3(n − j)
/// rows zero, which the log-determinant updates skip (logdet_greedy.h). U has no columns when
/// fewer than two keyframes see the landmark or their rays do not fix it (Λ_l = 0).
///
/// The same Λ_l is also kept in its factors (6.18)-(6.19): the whitened 2×3 Jacobians F_k of the
/// visible keyframes and log det EᵀE, EᵀE = Σ F_kᵀF_k. The gain of logdet_greedy.h works on these
/// (a 2m × 2m problem, no U needed); they are empty exactly when Λ_l = 0.
///
/// With pose states each keyframe's block is 6 rows, [p_k; θ_k], and each visible keyframe also has
/// its rotation block Fr_k = ∂r_k/∂θ_k; F (the position blocks) is still −∂r_k/∂l.
struct TrailInformation {
  Eigen::MatrixXd U;          ///< s n × k, k = 2m − 3 (s n × 0 when not formed, see InformationOptions)
  int visible_keyframes = 0;  ///< m: predicted keyframes that see the landmark
  int first_row = 0;          ///< rows of U before this one are zero
  std::vector<Eigen::Matrix<double, 2, 3>> F;   ///< F_k of each visible keyframe, in time order
  std::vector<Eigen::Matrix<double, 2, 3>> Fr;  ///< pose states: ∂r_k/∂θ_k of each; else empty
  std::vector<int> rows;      ///< row of each keyframe's block in U and Λ: rowOf(k, n, block)
  double logdet_EtE = 0.0;    ///< log det Σ F_kᵀF_k (the landmark's own information)
  int block = 3;              ///< s: rows per keyframe, 3 (positions) or 6 (poses)
  /// Λ_l (s n × s n): U Uᵀ, or from the blocks F (and Fr) when U was not formed.
  Eigen::MatrixXd lambda() const;
  /// True when Λ_l is given by the blocks F (trailInformation's output), false for a bare U.
  bool structured() const { return !F.empty(); }
  /// Row block of scored keyframe k (0 = the oldest: the first after now, or with known keyframes
  /// (trailInformation's `observed`) the oldest of them) in U and Λ: s (n − 1 − k).
  static int rowOf(int k, int n, int block = 3) { return block * (n - 1 - k); }
};

/// A predicted camera pose: R_cw = (R_k R_bc)ᵀ and the camera centre p_k + R_k p_bc (6.15), formed
/// once per future keyframe and camera rather than per landmark.
struct PredictedView {
  Eigen::Matrix3d R_cw;
  Eigen::Vector3d p_wc;
  Eigen::Matrix3d R_cb;  ///< R_bcᵀ (the rotation Jacobian of pose states)
  Eigen::Vector3d p_bc;  ///< the camera's position in the body frame
};
PredictedView predictedView(const Pose& T_wb, const PredictionCamera& cam);
std::vector<PredictedView> predictedViews(const std::vector<Pose>& T_wb, const PredictionCamera& cam);

/// One predicted observation: the 2-row bearing residual's Jacobian F_k = ∂r_k/∂p_k (= −∂r_k/∂l),
/// whitened (6.15)-(6.17). False when keyframe pose T_wb does not see p_w.
bool predictObservation(const Pose& T_wb, const PredictionCamera& cam, const Eigen::Vector3d& p_w,
                        const InformationOptions& options, Eigen::Matrix<double, 2, 3>* F);
bool predictObservation(const PredictedView& view, const PredictionCamera& cam, const Eigen::Vector3d& p_w,
                        const InformationOptions& options, Eigen::Matrix<double, 2, 3>* F);
/// The same with the rotation Jacobian Fr = ∂r_k/∂θ_k of the body-frame attitude error θ_k,
/// R_k ← R_k Exp(θ_k) (pose states; see the file comment).
bool predictObservation(const PredictedView& view, const PredictionCamera& cam, const Eigen::Vector3d& p_w,
                        const InformationOptions& options, Eigen::Matrix<double, 2, 3>* F,
                        Eigen::Matrix<double, 2, 3>* Fr);
bool predictObservation(const Pose& T_wb, const PredictionCamera& cam, const Eigen::Vector3d& p_w,
                        const InformationOptions& options, Eigen::Matrix<double, 2, 3>* F,
                        Eigen::Matrix<double, 2, 3>* Fr);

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
/// The same from the views of predictedViews(T_wb, cam) (the selector forms them once per camera).
/// `observed`, when given, restricts the first observed->size() views to those it marks: keyframes
/// whose actual observations are known (the current window's), where the trail is scored only
/// where it was seen; the views after them are predictions, scored where the landmark projects.
TrailInformation trailInformation(const std::vector<PredictedView>& views, const PredictionCamera& cam,
                                  const Eigen::Vector3d& p_w, const InformationOptions& options,
                                  const std::vector<char>* observed = nullptr);

}  // namespace msvio::selection
