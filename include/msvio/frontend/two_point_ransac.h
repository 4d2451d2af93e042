#pragma once
/// @file Gyro-aided 2-point RANSAC (thesis 3.1.3, eq. 3.1-3.5) and the gyro integration that
/// feeds it.
///
/// With the relative rotation R_kk1 = R_{c_k c_{k+1}} known from the gyro, the epipolar
/// constraint between bearings u_k (frame k) and u_{k+1} (frame k+1) of one point reads
///   t · n = 0,   n = u_k × R_kk1 u_{k+1}                       (eq. 3.3, 3.4)
/// where t = p_{c_k c_{k+1}} (the position of camera k+1 in camera k) is known up to scale.
/// Two correspondences fix it: t ∝ n_a × n_b (eq. 3.5). Each hypothesis is scored over all
/// correspondences by the Sampson (first-order two-view reprojection) error
///   e = |t̂ · n| / sqrt(|t̂ × u_k|² + |t̂ × R u_{k+1}|²)       [rad on the unit sphere]
/// which approximates the thesis' "reprojection error of the triangulated point" without the
/// triangulation, and stays finite for zero translation (every low-parallax point is then an
/// inlier, so a static or purely rotating camera rejects nothing). Features with parallax above
/// `cheirality_min_parallax_rad` must in addition triangulate in front of both cameras; this
/// also fixes the sign of t̂.

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "msvio/core/measurements.h"
#include "msvio/core/status.h"
#include "msvio/core/time.h"

namespace msvio {

struct TwoPointRansacOptions {
  double threshold_rad = 1.0 / 458.0;       ///< [rad] Sampson-error inlier threshold (≈ px / focal)
  double confidence = 0.999;                ///< [-] probability of drawing one all-inlier pair
  int max_iterations = 200;                 ///< [-]
  double cheirality_min_parallax_rad = 5.0 / 458.0;  ///< [rad] see file comment
  uint32_t seed = 20240601;                 ///< [-] std::mt19937 seed; reseeded on every call
  bool refine = true;  ///< least-squares re-estimate of t̂ from the inliers, then re-classify
};

struct TwoPointRansacResult {
  /// Unit translation direction t̂ = p_{c_k c_{k+1}} / |p| in camera frame k. Meaningful only
  /// when `translation_observable`.
  Eigen::Vector3d t_dir = Eigen::Vector3d::UnitZ();
  std::vector<uint8_t> inlier;   ///< 1 per inlier correspondence, same order as the input
  int num_inliers = 0;
  int iterations = 0;            ///< hypotheses drawn
  /// Median rotation-compensated parallax |n| of the input [rad].
  double median_parallax_rad = 0.0;
  /// False when no hypothesis had a well-conditioned pair (all parallax at noise level):
  /// then every correspondence is kept and t_dir is arbitrary.
  bool translation_observable = false;
};

/// Runs the 2-point RANSAC on undistorted normalized-plane correspondences xn_k[i] ↔ xn_k1[i]
/// with R_kk1 = R_{c_k c_{k+1}} (takes frame k+1 vectors into frame k, eq. 3.1).
/// Fails on mismatched sizes or non-finite input. Fewer than 2 correspondences: all kept.
Result<TwoPointRansacResult> twoPointRansac(const std::vector<Eigen::Vector2d>& xn_k,
                                            const std::vector<Eigen::Vector2d>& xn_k1,
                                            const Eigen::Matrix3d& R_kk1,
                                            const TwoPointRansacOptions& options);

/// Sampson error of one correspondence (bearings, not necessarily unit) for translation
/// direction t (any norm > 0) and rotation R_kk1 [rad]; see the file comment.
double twoPointSampsonError(const Eigen::Vector3d& u_k, const Eigen::Vector3d& u_k1,
                            const Eigen::Matrix3d& R_kk1, const Eigen::Vector3d& t);

/// How the gyro is integrated (integrateGyro, integrateGyroHeld).
struct GyroIntegration {
  /// Intrinsics: the rates are corrected as L_ω (ω̂ − b_ω) (3.12 without noise; I unless the IMU
  /// intrinsics are estimated, App. B.3).
  Eigen::Matrix3d L_w = Eigen::Matrix3d::Identity();
  /// false: eq. 3.2 as written, each sub-interval at the rate of the sample that closes it (the
  /// front-end's prediction: fast, first order). true: at the mean of the rates at its two ends
  /// (linearly interpolated between samples; second order, like the preintegration's midpoint
  /// rule) — the derotation of asynchronous trails, where a 2.5 ms lag of the rate at 1 rad/s²
  /// would move a 67 ms-old observation by ~0.2 px.
  bool midpoint = false;
  /// [ns] integrateGyroHeld: how long past the newest sample its reading may be held (the sample
  /// after an image has usually not arrived yet when the image is processed, at 15-20 Hz /
  /// 200 Hz); longer gaps give no rotation.
  Timestamp max_hold_ns = 50'000'000;
};

/// Integration of the gyro over [t0_ns, t1_ns], eq. 3.2: the product of [1, ½ (t_i - t_{i-1}) ω_i]
/// over the samples, each sub-interval clipped to [t0, t1] (the first sample at or after t1 closes
/// the last one); ω_i per GyroIntegration::midpoint. The quaternion is renormalized after every
/// step. Returns q_{b(t0) b(t1)} (takes IMU-frame vectors at t1 into the IMU frame at t0).
/// `samples` sorted by time; fails if they do not cover [t0, t1].
Result<Eigen::Quaterniond> integrateGyro(const std::vector<ImuSample>& samples, Timestamp t0_ns,
                                         Timestamp t1_ns,
                                         const Eigen::Vector3d& gyro_bias = Eigen::Vector3d::Zero(),
                                         const GyroIntegration& how = GyroIntegration());

/// q_{b(t0) b(t1)} for t0 ≤ t1: integrateGyro over [t0, min(t1, newest sample)], then the newest
/// (corrected) reading held over the rest, at most `how.max_hold_ns`. nullopt when the samples
/// start after t0, end more than max_hold_ns before t1, or t1 < t0. The one gyro rotation of the
/// pipeline: the front-end's prediction (eq. 3.1-3.2) and the derotation of asynchronous trails
/// (docs/multicamera.md) both use it.
std::optional<Eigen::Quaterniond> integrateGyroHeld(const std::vector<ImuSample>& samples, Timestamp t0_ns,
                                                    Timestamp t1_ns, const Eigen::Vector3d& gyro_bias,
                                                    const GyroIntegration& how = GyroIntegration());

/// Camera relative rotation from the IMU one, eq. 3.1: R_{c_k c_{k+1}} = R_bcᵀ R_ω R_bc.
inline Eigen::Matrix3d cameraRelativeRotation(const Eigen::Matrix3d& R_bc,
                                              const Eigen::Quaterniond& q_bk_bk1) {
  return R_bc.transpose() * q_bk_bk1.toRotationMatrix() * R_bc;
}

}  // namespace msvio
