#include "msvio/init/vi_alignment.h"

#include <cmath>

#include <Eigen/QR>

#include "msvio/core/so3.h"

namespace msvio {

Result<Eigen::Vector3d> estimateGyroBias(const std::vector<Eigen::Quaterniond>& q_body,
                                         std::vector<Preintegrator>& imu, const AlignmentOptions& options) {
  const size_t n = q_body.size();
  if (n < 2 || imu.size() != n - 1) {
    return Status::Errorf("gyro bias: need n >= 2 orientations and n-1 preintegrations, got {} and {}", n,
                          imu.size());
  }
  Eigen::Vector3d b_w = imu.front().linearizationGyroBias();
  for (int pass = 0; pass < options.gyro_bias_iterations; ++pass) {
    // (3.226)-(3.227): A = Σ JᵀJ, b = Σ Jᵀ r with r the residual rotation between the SfM delta
    // and the preintegrated delta at the current linearization. We use Log(·) for r instead of
    // the small-angle 2·vec(·) of (3.221): identical to first order, exact for larger residuals.
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    for (size_t k = 0; k + 1 < n; ++k) {
      const Eigen::Matrix3d J = imu[k].J_theta_bw();
      const Eigen::Quaterniond q_res = imu[k].delta().gamma.conjugate() * q_body[k].conjugate() * q_body[k + 1];
      const Eigen::Vector3d r = logQuat(q_res.normalized());
      A += J.transpose() * J;
      b += J.transpose() * r;
    }
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(A);
    if (ldlt.info() != Eigen::Success || ldlt.rcond() < 1e-12) {
      return Status::Error("gyro bias: the rotation Jacobians are degenerate (no rotation in the window?)");
    }
    const Eigen::Vector3d delta = ldlt.solve(b);
    b_w += delta;
    if (!b_w.allFinite() || b_w.norm() > options.max_gyro_bias) {
      return Status::Errorf("gyro bias: estimate |b_w| = {:.4f} rad/s is implausible (> {:.4f})", b_w.norm(),
                            options.max_gyro_bias);
    }
    for (auto& p : imu) p.repropagate(p.linearizationAccBias(), b_w);
  }
  return b_w;
}

namespace {

/// Fills the 6 rows of keyframe pair k of (3.231): unknowns [u_0 .. u_{n−1}, g, s] (or, with
/// `g_fixed`, [u, w1, w2, s] of (3.233) where g = g_fixed + B w).
void fillPairRows(int k, int n, const std::vector<Eigen::Matrix3d>& R, const std::vector<Eigen::Vector3d>& p_c,
                  const Eigen::Vector3d& p_bc, const Preintegrator& pre, const Eigen::Matrix<double, 3, 2>* B,
                  const Eigen::Vector3d* g_fixed, Eigen::MatrixXd& A, Eigen::VectorXd& y) {
  const double dt = pre.deltaT();
  const int row = 6 * k;
  const int g_col = 3 * n;
  const int s_col = B ? 3 * n + 2 : 3 * n + 3;
  const Eigen::Matrix3d RkT = R[k].transpose();
  const Eigen::Matrix3d RkT_Rk1 = RkT * R[k + 1];
  // α = s Rkᵀ(p̄_{k+1} − p̄_k) − Δt u_k − ½Δt² Rkᵀ g + p_bc − RkᵀR_{k+1} p_bc
  A.block<3, 3>(row, 3 * k) = -dt * Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d Gα = -0.5 * dt * dt * RkT;
  A.block<3, 1>(row, s_col) = RkT * (p_c[k + 1] - p_c[k]);
  y.segment<3>(row) = pre.delta().alpha - p_bc + RkT_Rk1 * p_bc;
  // β = RkᵀR_{k+1} u_{k+1} − u_k − Δt Rkᵀ g
  A.block<3, 3>(row + 3, 3 * k) = -Eigen::Matrix3d::Identity();
  A.block<3, 3>(row + 3, 3 * (k + 1)) = RkT_Rk1;
  const Eigen::Matrix3d Gβ = -dt * RkT;
  y.segment<3>(row + 3) = pre.delta().beta;
  if (B) {
    A.block<3, 2>(row, g_col) = Gα * *B;
    A.block<3, 2>(row + 3, g_col) = Gβ * *B;
    y.segment<3>(row) -= Gα * *g_fixed;
    y.segment<3>(row + 3) -= Gβ * *g_fixed;
  } else {
    A.block<3, 3>(row, g_col) = Gα;
    A.block<3, 3>(row + 3, g_col) = Gβ;
  }
}

/// Orthonormal basis of the tangent plane at direction d.
Eigen::Matrix<double, 3, 2> tangentBasis(const Eigen::Vector3d& d) {
  const Eigen::Vector3d a = d.normalized();
  const Eigen::Vector3d tmp = std::abs(a.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d b1 = (tmp - a * a.dot(tmp)).normalized();
  Eigen::Matrix<double, 3, 2> B;
  B.col(0) = b1;
  B.col(1) = a.cross(b1);
  return B;
}

/// Least squares with column equilibration: velocities, gravity and scale have very different
/// magnitudes, so each column is scaled to unit norm before a rank-revealing QR. (The thesis
/// solves the normal equations; QR gives the same minimizer with the condition number's square root.)
Eigen::VectorXd solveEquilibrated(const Eigen::MatrixXd& A, const Eigen::VectorXd& y) {
  Eigen::VectorXd scale = A.colwise().norm().transpose();
  for (Eigen::Index i = 0; i < scale.size(); ++i) scale(i) = scale(i) > 0 ? 1.0 / scale(i) : 1.0;
  const Eigen::MatrixXd As = A * scale.asDiagonal();
  const Eigen::VectorXd xs = As.colPivHouseholderQr().solve(y);
  return scale.asDiagonal() * xs;
}

}  // namespace

Result<VelocityGravityScale> estimateVelocityGravityScale(const std::vector<Eigen::Matrix3d>& R_k,
                                                          const std::vector<Eigen::Vector3d>& p_c,
                                                          const Eigen::Vector3d& p_bc,
                                                          const std::vector<Preintegrator>& imu,
                                                          double gravity_magnitude, const AlignmentOptions& options) {
  const int n = static_cast<int>(R_k.size());
  if (n < 3 || static_cast<int>(p_c.size()) != n || static_cast<int>(imu.size()) != n - 1) {
    return Status::Errorf("alignment: need n >= 3 poses and n-1 preintegrations (got {}, {}, {})", n, p_c.size(),
                          imu.size());
  }
  // (3.231) stacked over all successive pairs.
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(6 * (n - 1), 3 * n + 4);
  Eigen::VectorXd y(6 * (n - 1));
  for (int k = 0; k + 1 < n; ++k) fillPairRows(k, n, R_k, p_c, p_bc, imu[k], nullptr, nullptr, A, y);
  Eigen::VectorXd x = solveEquilibrated(A, y);
  Eigen::Vector3d g = x.segment<3>(3 * n);
  double s = x(3 * n + 3);
  if (!x.allFinite()) return Status::Error("alignment: least-squares solution is not finite");
  if (std::abs(g.norm() - gravity_magnitude) > options.gravity_magnitude_tolerance) {
    return Status::Errorf("alignment: gravity magnitude {:.3f} m/s^2 is too far from {:.3f} (scale {:.4f})",
                          g.norm(), gravity_magnitude, s);
  }
  // (3.232)-(3.234): refine on the sphere |g| = gravity_magnitude.
  g = g.normalized() * gravity_magnitude;
  for (int it = 0; it < options.gravity_refinement_iterations; ++it) {
    const Eigen::Matrix<double, 3, 2> B = tangentBasis(g);
    Eigen::MatrixXd A2 = Eigen::MatrixXd::Zero(6 * (n - 1), 3 * n + 3);
    Eigen::VectorXd y2(6 * (n - 1));
    for (int k = 0; k + 1 < n; ++k) fillPairRows(k, n, R_k, p_c, p_bc, imu[k], &B, &g, A2, y2);
    x = solveEquilibrated(A2, y2);
    if (!x.allFinite()) return Status::Error("alignment: refined solution is not finite");
    g = (g + B * x.segment<2>(3 * n)).normalized() * gravity_magnitude;
    s = x(3 * n + 2);
  }
  if (!(s > 0.0)) return Status::Errorf("alignment: non-positive metric scale {:.5f}", s);
  VelocityGravityScale out;
  out.g = g;
  out.scale = s;
  for (int k = 0; k < n; ++k) out.v_body.push_back(x.segment<3>(3 * k));
  return out;
}

Pose levelWorldFromSfm(const Eigen::Vector3d& g_sfm, const Pose& T_sfm_b0) {
  // Tilt: rotate g to (0, 0, −|g|); then remove the first body frame's yaw (3.7.4).
  const Eigen::Matrix3d R_tilt =
      Eigen::Quaterniond::FromTwoVectors(g_sfm.normalized(), -Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const double yaw0 = yawOf(R_tilt * T_sfm_b0.R());
  const Eigen::Matrix3d R_w_sfm = rotZ(-yaw0) * R_tilt;
  return Pose(Eigen::Quaterniond(R_w_sfm).normalized(), -(R_w_sfm * T_sfm_b0.p));
}

}  // namespace msvio
