#include "msvio/backend/factors/reprojection_factor.h"

#include <cmath>

#include "msvio/backend/manifold.h"
#include "msvio/core/so3.h"

namespace msvio {


ReprojectionFactor::ReprojectionFactor(const Eigen::Vector2d& h_i, const Eigen::Vector2d& z_j, const Pose& T_b_ci,
                                       const Pose& T_b_cj, const Eigen::Matrix2d& sqrt_info)
    : h_i_(h_i.x(), h_i.y(), 1.0),
      z_j_(z_j),
      R_b_ci_(T_b_ci.R()),
      R_b_cj_(T_b_cj.R()),
      p_b_ci_(T_b_ci.p),
      p_b_cj_(T_b_cj.p),
      sqrt_info_(sqrt_info) {}

bool evaluateReprojection(const Eigen::Vector3d& h, double rho, const double* pose_i, const double* pose_j,
                          const Eigen::Matrix3d& R_b_ci, const Eigen::Vector3d& p_b_ci, const Eigen::Matrix3d& R_b_cj,
                          const Eigen::Vector3d& p_b_cj, const Eigen::Vector2d& z_j, const Eigen::Matrix2d& sqrt_info,
                          double* residuals, double* const* pose_jacobians, Eigen::Matrix<double, 2, 3>* J_pci) {
  Eigen::Map<const Eigen::Vector3d> p_i(pose_i), p_j(pose_j);
  const Eigen::Quaterniond q_i = Eigen::Map<const Eigen::Quaterniond>(pose_i + 3).normalized();
  const Eigen::Quaterniond q_j = Eigen::Map<const Eigen::Quaterniond>(pose_j + 3).normalized();
  if (!(std::abs(rho) > 1e-12)) return false;
  const Eigen::Matrix3d R_i = q_i.toRotationMatrix(), R_j = q_j.toRotationMatrix();

  ReprojectionGeometry g;
  g.p_bi = R_b_ci * (h / rho) + p_b_ci;              // (3.136)-(3.137)
  g.p_w = R_i * g.p_bi + p_i;                          // (3.138)
  g.p_bj = R_j.transpose() * (g.p_w - p_j);            // (3.139)
  g.a = R_b_cj.transpose() * (g.p_bj - p_b_cj);        // (3.140)
  if (!(std::abs(g.a.z()) > kMinProjectionDepth)) return false;
  Eigen::Map<Eigen::Vector2d> r(residuals);
  r = sqrt_info * (g.a.head<2>() / g.a.z() - z_j);     // (3.142)
  const bool any_pose = pose_jacobians != nullptr && (pose_jacobians[0] != nullptr || pose_jacobians[1] != nullptr);
  if (!any_pose && J_pci == nullptr) return true;

  // (3.143): ∂r/∂x = S ∂z/∂a ∂a/∂x.
  const Eigen::Matrix<double, 2, 3> S_dz = sqrt_info * projectionJacobian(g.a);
  const Eigen::Matrix3d R_cb_RjT = R_b_cj.transpose() * R_j.transpose();
  const Eigen::Matrix<double, 2, 3> S_dz_R = S_dz * R_cb_RjT;
  if (any_pose && pose_jacobians[0] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 2, 7, Eigen::RowMajor>> J(pose_jacobians[0]);
    J.leftCols<3>() = S_dz_R;                                            // (3.145)
    const Eigen::Matrix<double, 2, 3> J_th = -S_dz_R * R_i * skew(g.p_bi);  // (3.155)
    ambientFromTangent<2>(J_th, q_i, J.rightCols<4>());
  }
  if (any_pose && pose_jacobians[1] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 2, 7, Eigen::RowMajor>> J(pose_jacobians[1]);
    J.leftCols<3>() = -S_dz_R;                                                  // (3.146)
    const Eigen::Matrix<double, 2, 3> J_th = S_dz * R_b_cj.transpose() * skew(g.p_bj);  // (3.164)
    ambientFromTangent<2>(J_th, q_j, J.rightCols<4>());
  }
  if (J_pci != nullptr) *J_pci = S_dz_R * R_i * R_b_ci;  // ∂a/∂p_ci = R_cj,b R_j^T R_i R_b,ci
  return true;
}

bool ReprojectionFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const double rho = parameters[2][0];
  Eigen::Matrix<double, 2, 3> J_pci;
  const bool want_rho = jacobians != nullptr && jacobians[2] != nullptr;
  if (!evaluateReprojection(h_i_, rho, parameters[0], parameters[1], R_b_ci_, p_b_ci_, R_b_cj_, p_b_cj_, z_j_,
                            sqrt_info_, residuals, jacobians, want_rho ? &J_pci : nullptr)) {
    return false;
  }
  if (want_rho) {
    Eigen::Map<Eigen::Vector2d> J(jacobians[2]);
    J = J_pci * h_i_ * (-1.0 / (rho * rho));  // (3.147)-(3.148): ∂p_ci/∂ρ = −h_i / ρ²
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
  if (!(std::abs(a.z()) > kMinProjectionDepth)) return false;
  Eigen::Map<Eigen::Vector2d> r(residuals);
  r = sqrt_info_ * (a.head<2>() / a.z() - z_2_);
  if (jacobians != nullptr && jacobians[0] != nullptr) {
    Eigen::Map<Eigen::Vector2d> J(jacobians[0]);
    J = sqrt_info_ * projectionJacobian(a) * d_ * (-1.0 / (rho * rho));
  }
  return true;
}

}  // namespace msvio
