#include "msvio/backend/factors/reprojection_factor.h"

#include <cmath>

#include "msvio/backend/manifold.h"
#include "msvio/core/so3.h"

namespace msvio {

namespace {
// Depth below which the projection (3.131) is treated as a numerical failure [m].
constexpr double kMinDepth = 1e-9;

// dz/da (3.144).
Eigen::Matrix<double, 2, 3> projectionJacobian(const Eigen::Vector3d& a) {
  const double iz = 1.0 / a.z();
  Eigen::Matrix<double, 2, 3> J;
  J << iz, 0.0, -a.x() * iz * iz, 0.0, iz, -a.y() * iz * iz;
  return J;
}
}  // namespace

ReprojectionFactor::ReprojectionFactor(const Eigen::Vector2d& h_i, const Eigen::Vector2d& z_j, const Pose& T_b_ci,
                                       const Pose& T_b_cj, const Eigen::Matrix2d& sqrt_info)
    : h_i_(h_i.x(), h_i.y(), 1.0),
      z_j_(z_j),
      R_b_ci_(T_b_ci.R()),
      R_b_cj_(T_b_cj.R()),
      p_b_ci_(T_b_ci.p),
      p_b_cj_(T_b_cj.p),
      sqrt_info_(sqrt_info) {}

bool ReprojectionFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  Eigen::Map<const Eigen::Vector3d> p_i(parameters[0]), p_j(parameters[1]);
  const Eigen::Quaterniond q_i = Eigen::Map<const Eigen::Quaterniond>(parameters[0] + 3).normalized();
  const Eigen::Quaterniond q_j = Eigen::Map<const Eigen::Quaterniond>(parameters[1] + 3).normalized();
  const double rho = parameters[2][0];
  if (!(std::abs(rho) > 1e-12)) return false;
  const Eigen::Matrix3d R_i = q_i.toRotationMatrix(), R_j = q_j.toRotationMatrix();

  ReprojectionGeometry g;
  g.p_bi = R_b_ci_ * (h_i_ / rho) + p_b_ci_;          // (3.136)-(3.137)
  g.p_w = R_i * g.p_bi + p_i;                          // (3.138)
  g.p_bj = R_j.transpose() * (g.p_w - p_j);            // (3.139)
  g.a = R_b_cj_.transpose() * (g.p_bj - p_b_cj_);      // (3.140)
  if (!(std::abs(g.a.z()) > kMinDepth)) return false;
  Eigen::Map<Eigen::Vector2d> r(residuals);
  r = sqrt_info_ * (g.a.head<2>() / g.a.z() - z_j_);   // (3.142)
  if (jacobians == nullptr) return true;

  // (3.143): ∂r/∂x = S ∂z/∂a ∂a/∂x.
  const Eigen::Matrix<double, 2, 3> S_dz = sqrt_info_ * projectionJacobian(g.a);
  const Eigen::Matrix3d R_cb_RjT = R_b_cj_.transpose() * R_j.transpose();
  const Eigen::Matrix<double, 2, 3> S_dz_R = S_dz * R_cb_RjT;
  if (jacobians[0] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 2, 7, Eigen::RowMajor>> J(jacobians[0]);
    J.leftCols<3>() = S_dz_R;                                            // (3.145)
    const Eigen::Matrix<double, 2, 3> J_th = -S_dz_R * R_i * skew(g.p_bi);  // (3.155)
    ambientFromTangent<2>(J_th, q_i, J.rightCols<4>());
  }
  if (jacobians[1] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 2, 7, Eigen::RowMajor>> J(jacobians[1]);
    J.leftCols<3>() = -S_dz_R;                                                  // (3.146)
    const Eigen::Matrix<double, 2, 3> J_th = S_dz * R_b_cj_.transpose() * skew(g.p_bj);  // (3.164)
    ambientFromTangent<2>(J_th, q_j, J.rightCols<4>());
  }
  if (jacobians[2] != nullptr) {
    Eigen::Map<Eigen::Vector2d> J(jacobians[2]);
    J = S_dz_R * (R_i * (R_b_ci_ * h_i_)) * (-1.0 / (rho * rho));  // (3.147)-(3.148)
  }
  return true;
}

ReprojectionFactorSameFrame::ReprojectionFactorSameFrame(const Eigen::Vector2d& h_i, const Eigen::Vector2d& z_2,
                                                         const Pose& T_b_c1, const Pose& T_b_c2,
                                                         const Eigen::Matrix2d& sqrt_info)
    : z_2_(z_2), sqrt_info_(sqrt_info) {
  const Eigen::Matrix3d R_c2b = T_b_c2.R().transpose();
  d_ = R_c2b * T_b_c1.R() * Eigen::Vector3d(h_i.x(), h_i.y(), 1.0);
  e_ = R_c2b * (T_b_c1.p - T_b_c2.p);
}

bool ReprojectionFactorSameFrame::Evaluate(double const* const* parameters, double* residuals,
                                           double** jacobians) const {
  const double rho = parameters[0][0];
  if (!(std::abs(rho) > 1e-12)) return false;
  const Eigen::Vector3d a = d_ / rho + e_;
  if (!(std::abs(a.z()) > kMinDepth)) return false;
  Eigen::Map<Eigen::Vector2d> r(residuals);
  r = sqrt_info_ * (a.head<2>() / a.z() - z_2_);
  if (jacobians != nullptr && jacobians[0] != nullptr) {
    Eigen::Map<Eigen::Vector2d> J(jacobians[0]);
    J = sqrt_info_ * projectionJacobian(a) * d_ * (-1.0 / (rho * rho));
  }
  return true;
}

}  // namespace msvio
