#pragma once
/// @file Covariance alignment (thesis H.5) and consistency (NEES) of an estimate whose pose
/// covariance is supplied. Covariance convention (io::StampedCovariance): 6x6 over
/// [δp world, δθ body right perturbation]. With the alignment p_al = s ΔR p + Δp,
/// R_al = ΔR R, the aligned covariance is J Σ J^T with J = blockdiag(s ΔR, I): for 4-DOF this
/// is (H.15), Σpp,al = Rz(Δψ) Σpp Rz(Δψ)^T, and the attitude block needs no alignment.
///
/// NEES (normalized estimation error squared) per pose: ε = e^T Σ^-1 e with
///   position (3 DOF): e = p_gt − p_al, Σ = Σpp,al;
///   rotation (3 DOF): e = Log(R_al^T R_gt), Σ = Σθθ;
///   yaw      (1 DOF): e = uᵀ e_θ, σψ² = uᵀ Σθθ u, u = R_alᵀ e_z the world vertical in the body
///                     (the heading change about gravity);
///   tilt     (2 DOF): e = T e_θ, Σ = T Σθθ Tᵀ, T the two unit rows orthogonal to u (the
///                     attitude gravity makes observable) — headingTiltBasis; for a level body
///                     these are the first-order ZYX yaw and roll/pitch, and unlike Euler angles
///                     they are defined for any IMU mounting (EuRoC's x-up IMU sits near the
///                     ZYX singularity, pitch ≈ 67°, where Euler yaw mixes tilt in);
///   pose     (6 DOF): e = [e_p, e_θ], Σ = Σal.
/// For a consistent estimator E[ε] = DOF and ε ~ χ²(DOF).

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "msvio/core/params.h"
#include "msvio/core/pose.h"
#include "msvio/core/status.h"
#include "msvio/eval/alignment.h"
#include "msvio/eval/association.h"
#include "msvio/io/trajectory_io.h"

namespace msvio::eval {

struct ConsistencyOptions {
  double confidence = 0.95;        ///< [-] probability of the chi-square bounds
  double stamp_tolerance = 1e-6;   ///< [s] covariance and estimate stamps closer than this match

  template <class V>
  void visitFields(V& v) {
    v("confidence", confidence, "[-] probability of the NEES chi-square bounds", Constraint::range(0.5, 0.9999));
    v("stamp_tolerance", stamp_tolerance, "[s] largest covariance-to-estimate stamp difference that matches",
      Constraint::nonNegative());
  }
};

/// NEES summary of one error block.
struct NeesResult {
  int dof = 0;
  std::size_t count = 0;
  double mean = 0.0;              ///< average NEES (ANEES); ≈ dof when consistent
  double median = 0.0;
  double bound = 0.0;             ///< chi2 quantile(confidence, dof) for a single NEES
  double fraction_inside = 0.0;   ///< share of poses with NEES <= bound (≈ confidence when consistent)
  double mean_lower = 0.0;        ///< two-sided confidence interval of the ANEES of `count`
  double mean_upper = 0.0;        ///< independent samples: chi2(N dof) quantiles / N
  /// Effective independent poses of the NEES series (statistics.h effectiveSampleSize), and the
  /// ANEES interval with that many: the honest interval for errors correlated in time.
  double effective_count = 0.0;
  double mean_lower_effective = 0.0;
  double mean_upper_effective = 0.0;
  std::vector<double> values;     ///< per matched pose
};

/// Consistency of the aligned estimate.
struct ConsistencyResult {
  std::size_t matched = 0;        ///< associated poses with a covariance
  std::size_t unmatched = 0;      ///< associated poses without one (stamp not found)
  std::vector<std::size_t> pose_index;          ///< index into the association, per matched pose
  std::vector<Eigen::Vector3d> sigma_position;  ///< sqrt(diag Σpp,al) [m]
  std::vector<Eigen::Vector3d> sigma_euler;     ///< sqrt(diag(W Σθθ W^T)) ZYX roll, pitch, yaw [rad] (plots)
  NeesResult position, rotation, yaw, tilt, pose;  ///< all but position empty without gt rotation
};

/// ZYX Euler angles [roll φ, pitch θ, yaw ψ] of R = Rz(ψ) Ry(θ) Rx(φ) [rad] (A.4).
Eigen::Vector3d eulerZyx(const Eigen::Matrix3d& R);

/// Jacobian W = ∂[φ, θ, ψ]/∂δθ of the ZYX Euler angles of R Exp(δθ) at δθ = 0 (body-rate to
/// Euler-rate map). Singular at pitch ±90°.
Eigen::Matrix3d eulerZyxJacobian(const Eigen::Matrix3d& R);

/// Rows: u = R_wbᵀ e_z (a body-frame rotation error along u is a pure heading change about the
/// world vertical), then two unit vectors completing u to an orthonormal basis (the tilt axes).
Eigen::Matrix3d headingTiltBasis(const Eigen::Matrix3d& R_wb);

/// Aligns a [δp, δθ] covariance: J Σ J^T with J = blockdiag(s ΔR, I) (H.15 for 4-DOF).
Eigen::Matrix<double, 6, 6> alignCovariance(const Eigen::Matrix<double, 6, 6>& cov, const Alignment& alignment);

/// Summarizes a NEES series with `dof` degrees of freedom at `confidence`.
NeesResult summarizeNees(std::vector<double> values, int dof, double confidence);

/// Matches covariances to the associated poses by the estimate's own stamps
/// (est_stamps[assoc.est_index[i]]) and computes NEES of the aligned estimate `aligned`.
Result<ConsistencyResult> computeConsistency(const Association& assoc, const Trajectory& aligned,
                                             const std::vector<Timestamp>& est_stamps,
                                             const io::CovarianceSeries& covariances, const Alignment& alignment,
                                             const ConsistencyOptions& options);

}  // namespace msvio::eval
