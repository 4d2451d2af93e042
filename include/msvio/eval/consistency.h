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
///   yaw      (1 DOF): e = wrap(ψ_gt − ψ_al), σψ² = J_ψ Σθθ J_ψ^T (ZYX Euler yaw);
///   tilt     (2 DOF): e = wrap([φ, θ]_gt − [φ, θ]_al) (ZYX roll, pitch), Σ = W_rp Σθθ W_rp^T;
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
  std::vector<double> values;     ///< per matched pose
};

/// Consistency of the aligned estimate.
struct ConsistencyResult {
  std::size_t matched = 0;        ///< associated poses with a covariance
  std::size_t unmatched = 0;      ///< associated poses without one (stamp not found)
  std::vector<std::size_t> pose_index;          ///< index into the association, per matched pose
  std::vector<Eigen::Vector3d> sigma_position;  ///< sqrt(diag Σpp,al) [m]
  std::vector<Eigen::Vector3d> sigma_euler;     ///< sqrt(diag(W Σθθ W^T)) roll, pitch, yaw [rad]
  NeesResult position, rotation, yaw, tilt, pose;  ///< all but position empty without gt rotation
};

/// ZYX Euler angles [roll φ, pitch θ, yaw ψ] of R = Rz(ψ) Ry(θ) Rx(φ) [rad] (A.4).
Eigen::Vector3d eulerZyx(const Eigen::Matrix3d& R);

/// Jacobian W = ∂[φ, θ, ψ]/∂δθ of the ZYX Euler angles of R Exp(δθ) at δθ = 0 (body-rate to
/// Euler-rate map). Singular at pitch ±90°.
Eigen::Matrix3d eulerZyxJacobian(const Eigen::Matrix3d& R);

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
