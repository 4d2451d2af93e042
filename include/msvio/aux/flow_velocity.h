#pragma once
/// @file Horizontal velocity from a downward camera's planar-ground flow (thesis 4.3.1).
///
/// Features on a plane n_kᵀ X_k = d (n_k: the ground's unit normal in camera frame k, pointing
/// from the camera to the ground, from the attitude filter; d: the camera's height above the
/// ground, from the rangefinder, 4.31) move between frames k and k+1 by the homography (4.29)-(4.30)
///   X_{k+1} = R (I − c n_kᵀ / d) X_k,
/// R = R_{c_{k+1} c_k} the relative rotation, c the centre of camera k+1 in frame k. Instead of a
/// RANSAC homography and its four-way decomposition, R comes from the gyro (the thesis picks the
/// decomposition closest to it anyway) and n_k from the attitude filter, so the only unknown is
/// u = −c/d. With x̄ = [x; 1] a frame-k point, s = n_kᵀ x̄ and the de-rotated frame-k+1 point
/// x' = π(Rᵀ [x_{k+1}; 1]), the model x' = π(x̄ + s u) is linear in u:
///   s u_x − x'_x s u_z = x'_x − x_x,   s u_y − x'_y s u_z = x'_y − x_y,
/// solved by least squares with two rounds of inlier selection (normalized residual below
/// inlier_threshold). The camera velocity in frame k (4.32) and the IMU/level-frame velocities
/// (4.33)-(4.34) follow:
///   v_c = −u d / Δt,   v_i = R_ic v_c − ω_i × p_ic,   v_l = [I₂ 0] R_y(θ) R_x(φ) v_i.
/// Covariance: cov(u) = σ̂² (AᵀA)⁻¹ (σ̂² the residual variance, floored at pixel_sigma²), and
/// d's variance, mapped by J = ∂v_l/∂(u, d) (checked against central differences in
/// tests/aux/test_flow_velocity.cpp).
/// Rejected — no measurement — when fewer than min_features tracks are shared by both frames or
/// survive the inlier test ("too few features"), or when the inliers are below
/// min_inlier_fraction of the shared tracks: the flow does not fit one plane ("ground not planar").

#include <Eigen/Core>
#include <deque>
#include <optional>
#include <string>

#include "msvio/core/params.h"
#include "msvio/core/pose.h"
#include "msvio/frontend/feature_frame.h"

namespace msvio {

struct FlowVelocityOptions {
  int min_features = 12;              ///< tracks shared by two frames (and inliers) needed [-]
  double inlier_threshold = 0.004;    ///< normalized-plane residual of an inlier [-] (~2 px at f = 458)
  double min_inlier_fraction = 0.7;   ///< inliers / shared tracks below this: not one plane [-]
  double pixel_sigma = 0.0015;        ///< floor of the normalized-plane noise in the covariance [-]
  double min_depth_m = 0.03;          ///< no measurement below this camera height [m]

  template <class V>
  void visitFields(V& v) {
    v("min_features", min_features, "[-] tracks shared by consecutive downward frames (and inliers) needed",
      Constraint::range(3, 10000));
    v("inlier_threshold", inlier_threshold, "[-] normalized-plane residual of a planar-flow inlier",
      Constraint::positive());
    v("min_inlier_fraction", min_inlier_fraction, "[-] inlier fraction below which the ground is not planar",
      Constraint::range(0.0, 1.0));
    v("pixel_sigma", pixel_sigma, "[-] floor of the normalized-plane noise in the velocity covariance",
      Constraint::positive());
    v("min_depth_m", min_depth_m, "[m] no flow velocity below this camera height", Constraint::nonNegative());
  }
};

/// Everything the flow needs besides the two frames.
struct FlowGeometry {
  Eigen::Matrix3d R_c1c0 = Eigen::Matrix3d::Identity();  ///< rotation frame k → frame k+1 (gyro)
  Eigen::Vector3d n_c0 = Eigen::Vector3d::UnitZ();       ///< ground normal in frame k, camera → ground
  double depth_m = 1.0;                                  ///< camera height above the ground at k [m]
  double depth_var = 0.0;                                ///< its variance [m²]
  double dt_s = 0.05;                                    ///< t_{k+1} − t_k [s]
  Pose T_ic;                                             ///< camera in the IMU frame
  Eigen::Vector3d omega_i = Eigen::Vector3d::Zero();     ///< IMU angular rate [rad/s] (4.33)
  double roll = 0.0, pitch = 0.0;                        ///< IMU attitude (4.34) [rad]
};

struct FlowVelocity {
  Eigen::Vector2d v_l = Eigen::Vector2d::Zero();    ///< level-frame horizontal IMU velocity [m/s]
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();    ///< its covariance [m²/s²]
  Eigen::Vector3d u = Eigen::Vector3d::Zero();      ///< the fitted −c/d [-]
  int shared = 0;                                   ///< tracks in both frames
  int inliers = 0;
  double rms = 0.0;                                 ///< inlier residual RMS [-]
};

/// The result or why there is none ("too few features", "ground not planar", "too low").
struct FlowVelocityResult {
  std::optional<FlowVelocity> velocity;
  std::string rejected;
  int shared = 0;
  int inliers = 0;
};

FlowVelocityResult flowVelocity(const FeatureFrame& f0, const FeatureFrame& f1, const FlowGeometry& g,
                                const FlowVelocityOptions& options);

/// v_l of (4.32)-(4.34) from u and d; J (optional) = ∂v_l/∂(u, d), 2 × 4.
Eigen::Vector2d levelVelocityFromFlow(const Eigen::Vector3d& u, double d, const FlowGeometry& g,
                                      Eigen::Matrix<double, 2, 4>* J = nullptr);

/// The per-axis deviation of the recent flow velocities that (4.49)-(4.50) add to the
/// measurement noise. detrend false: the thesis' standard deviation about the mean, which counts
/// the motion itself as noise (10 frames during a 1.7 m/s² acceleration span 0.85 m/s). detrend
/// true: from the second differences d_k = v_k − 2 v_{k−1} + v_{k−2}, which remove any linear
/// trend; for white noise of σ, E[d²] = 6 σ², so σ̂² = Σ d² / (6 (N − 2)). Fewer than 2 (thesis)
/// or 3 (detrended) velocities: zero. For any number of axes (the depth velocity's three, 7.48).
template <int N>
Eigen::Matrix<double, N, 1> velocityDeviation(const std::deque<Eigen::Matrix<double, N, 1>>& recent, bool detrend) {
  using Vec = Eigen::Matrix<double, N, 1>;
  const size_t n = recent.size();
  Vec var = Vec::Zero();
  if (!detrend) {  // (4.49)
    if (n < 2) return var;
    Vec mean = Vec::Zero();
    for (const Vec& v : recent) mean += v;
    mean /= static_cast<double>(n);
    for (const Vec& v : recent) var += (v - mean).cwiseAbs2();
    return (var / static_cast<double>(n)).cwiseSqrt();
  }
  if (n < 3) return var;
  for (size_t k = 2; k < n; ++k) var += (recent[k] - 2.0 * recent[k - 1] + recent[k - 2]).cwiseAbs2();
  return (var / (6.0 * static_cast<double>(n - 2))).cwiseSqrt();
}
inline Eigen::Vector2d flowVelocityDeviation(const std::deque<Eigen::Vector2d>& recent, bool detrend) {
  return velocityDeviation<2>(recent, detrend);
}

}  // namespace msvio
