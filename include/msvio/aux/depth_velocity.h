#pragma once
/// @file 3D velocity from depth-aided 3D-2D feature correspondences (thesis 7.3, 7.5).
///
/// A feature i seen at normalized point h_{i,k−1} = [x; y; 1] with depth d_{i,k−1} (z in camera
/// frame k−1, from the registered depth image) is the 3D point P_i = d_{i,k−1} h_{i,k−1}; its
/// frame-k observation [x_{i,k}, y_{i,k}] satisfies (7.1) d_{i,k} h_{i,k} = R P_i + p with
/// R = R_{c_k c_{k−1}}, p = p_{c_k c_{k−1}}. Eliminating d_{i,k} (7.6)-(7.7):
///   r_i(p, R) = A_i (R P_i + p) = 0,   A_i = [e1ᵀ − x_{i,k} e3ᵀ; e2ᵀ − y_{i,k} e3ᵀ]   (7.9)
/// with ∂r_i/∂p = A_i (7.10) and ∂r_i/∂θ = −d_{i,k−1} A_i R [h_{i,k−1}]× for R Exp(θ) (7.14).
/// The thesis solves for (p, R) by nonlinear least squares (7.8). Here R comes from the gyro (as
/// for the planar flow, 4.3.1), so r_i is linear in p and p is a 3 × 3 weighted linear least
/// squares — no iterations, no initial guess:
///   p = (Σ A_iᵀ W_i A_i)⁻¹ Σ A_iᵀ W_i (−A_i R P_i),
/// W_i⁻¹ = σ_px² z_i² I + σ_d(d_i)² (A_i R h_i)(A_i R h_i)ᵀ: the normalized-plane noise scaled by
/// the frame-k depth z_i = e3ᵀ(R P_i + p) (r_i is z_i times the reprojection error) and the depth
/// noise σ_d = depth_noise_coeff · d² (floored at depth_sigma_floor_m). Outliers (a feature on a
/// depth edge, a wrong track): a deterministic RANSAC over pairs of correspondences (two give
/// four equations for three unknowns), scored by the reprojection error against
/// inlier_threshold, then two rounds of the weighted solve on the inliers.
/// Covariance: s² (Σ AᵀWA)⁻¹ (s² = max(1, χ²/(2n − 3)) from the inliers' whitened residuals) plus
/// the gyro rotation's uncertainty σ_θ² I through ∂p/∂θ = −(Σ AᵀWA)⁻¹ Σ AᵀW ∂r_i/∂θ (a rotation
/// error is shared by all features, so it enters p's covariance, not each W_i).
/// Velocity: the centre of camera k in frame k−1 is −Rᵀ p, so the camera velocity in frame k−1
/// is v_c = −Rᵀ p / Δt (7.45: the thesis writes p / Δt and leaves the frame implicit); then as
/// for the flow, v_i = R_ic v_c − ω_i × p_ic (4.33) and v_l = R_y(θ) R_x(φ) v_i keeping z (7.46),
/// cov(v_l) = J cov(p) Jᵀ with J = ∂v_l/∂p = −R_y R_x R_ic Rᵀ / Δt.

#include <Eigen/Core>
#include <deque>
#include <optional>
#include <string>

#include "msvio/aux/flow_velocity.h"
#include "msvio/core/params.h"
#include "msvio/frontend/feature_frame.h"

namespace msvio {

struct DepthVelocityOptions {
  int min_features = 8;              ///< correspondences with depth (and inliers) needed [-]
  double inlier_threshold = 0.004;   ///< reprojection error of an inlier, normalized plane [-] (~2 px at f = 458)
  double min_inlier_fraction = 0.5;  ///< inliers / correspondences below this: rejected [-]
  int ransac_iterations = 32;        ///< RANSAC hypotheses (pairs), deterministic [-]
  double pixel_sigma = 0.0015;       ///< normalized-plane noise of a track [-]
  double depth_noise_coeff = 0.002;  ///< σ_d = c d² of a depth pixel [1/m] (RealSense-like)
  double depth_sigma_floor_m = 0.001;  ///< floor of σ_d [m] (the 1 mm quantization of 16-bit depth)
  double rotation_sigma_rad = 5e-4;  ///< σ of each axis of the gyro's frame-to-frame rotation [rad]

  template <class V>
  void visitFields(V& v) {
    v("min_features", min_features, "[-] correspondences with depth (and inliers) needed for a velocity",
      Constraint::range(3, 10000));
    v("inlier_threshold", inlier_threshold, "[-] normalized-plane reprojection error of an inlier",
      Constraint::positive());
    v("min_inlier_fraction", min_inlier_fraction, "[-] inlier fraction below which no velocity is given",
      Constraint::range(0.0, 1.0));
    v("ransac_iterations", ransac_iterations, "[-] RANSAC hypotheses (pairs of correspondences)",
      Constraint::range(1, 10000));
    v("pixel_sigma", pixel_sigma, "[-] normalized-plane noise of a tracked feature", Constraint::positive());
    v("depth_noise_coeff", depth_noise_coeff, "[1/m] depth noise sigma = c d^2", Constraint::nonNegative());
    v("depth_sigma_floor_m", depth_sigma_floor_m, "[m] floor of the depth noise sigma", Constraint::positive());
    v("rotation_sigma_rad", rotation_sigma_rad, "[rad] sigma of the gyro's frame-to-frame rotation, per axis",
      Constraint::nonNegative());
  }
};

/// Everything besides the two frames (the frame-k−1 features carry depth_m).
struct DepthGeometry {
  Eigen::Matrix3d R_c1c0 = Eigen::Matrix3d::Identity();  ///< R = R_{c_k c_{k−1}} (gyro)
  double dt_s = 0.05;                                    ///< t_k − t_{k−1} [s]
  Pose T_ic;                                             ///< camera in the IMU frame
  Eigen::Vector3d omega_i = Eigen::Vector3d::Zero();     ///< IMU angular rate [rad/s] (4.33)
  double roll = 0.0, pitch = 0.0;                        ///< IMU attitude at k−1 (7.46) [rad]
};

struct DepthVelocity {
  Eigen::Vector3d v_l = Eigen::Vector3d::Zero();  ///< level-frame IMU velocity, z kept (7.46) [m/s]
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();  ///< its covariance [m²/s²]
  Eigen::Vector3d p = Eigen::Vector3d::Zero();    ///< the fitted p_{c_k c_{k−1}} [m]
  Eigen::Matrix3d cov_p = Eigen::Matrix3d::Zero();
  int correspondences = 0;                        ///< tracks in both frames with depth at k−1
  int inliers = 0;
  double rms = 0.0;                               ///< inlier reprojection RMS [-]
};

/// The result or why there is none ("too few features", "too few inliers").
struct DepthVelocityResult {
  std::optional<DepthVelocity> velocity;
  std::string rejected;
  int correspondences = 0;
  int inliers = 0;
};

/// One correspondence: the frame-k−1 point and depth, the frame-k normalized observation.
struct DepthCorrespondence {
  Eigen::Vector3d h0 = Eigen::Vector3d::UnitZ();  ///< [x; y; 1] at k−1
  double d0 = 1.0;                                ///< its depth (z) at k−1 [m]
  Eigen::Vector2d x1 = Eigen::Vector2d::Zero();   ///< normalized point at k
};

/// r_i of (7.9); J_p (7.10) and J_theta (7.14, for R Exp(θ)) optional.
Eigen::Vector2d depthResidual(const DepthCorrespondence& c, const Eigen::Matrix3d& R, const Eigen::Vector3d& p,
                              Eigen::Matrix<double, 2, 3>* J_p = nullptr,
                              Eigen::Matrix<double, 2, 3>* J_theta = nullptr);

/// The translation solve on given correspondences (RANSAC, weighted solve, covariance).
/// `inlier_mask` (optional) receives each correspondence's inlier flag.
std::optional<DepthVelocity> solveDepthTranslation(const std::vector<DepthCorrespondence>& cs, const Eigen::Matrix3d& R,
                                                   const DepthVelocityOptions& options, std::string* rejected,
                                                   std::vector<char>* inlier_mask = nullptr);

/// v_l of (7.45), (4.33), (7.46) from p; J (optional) = ∂v_l/∂p.
Eigen::Vector3d levelVelocityFromTranslation(const Eigen::Vector3d& p, const DepthGeometry& g,
                                             Eigen::Matrix3d* J = nullptr);

/// The measurement: tracks of f1 also in f0 (ids) with a valid depth_m in f0.
DepthVelocityResult depthVelocity(const FeatureFrame& f0, const FeatureFrame& f1, const DepthGeometry& g,
                                  const DepthVelocityOptions& options);

/// The UKF's prediction of the depth velocity (7.47) with the timing of the flow's (4.47) here:
/// two frames give the mean velocity over their interval, v(t_k) − ½Δt a_n with
/// a_n = R_y R_x (â − b_a) − g e3. x = [z, v_n, b_a]; Rl = R_y(θ) R_x(φ). Linear in x.
Eigen::Vector3d depthVelocityPrediction(const Eigen::VectorXd& x, const Eigen::Matrix3d& Rl, const Eigen::Vector3d& acc,
                                        double gravity, double half_dt);

/// flowVelocityDeviation for the three axes of (7.48).
inline Eigen::Vector3d depthVelocityDeviation(const std::deque<Eigen::Vector3d>& recent, bool detrend) {
  return velocityDeviation<3>(recent, detrend);
}

}  // namespace msvio
