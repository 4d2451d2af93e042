#include "msvio/backend/factors/anchored_reprojection_factor.h"

#include <cmath>

#include "msvio/backend/factors/reprojection_factor.h"

namespace msvio {

AnchoredReprojectionFactor::AnchoredReprojectionFactor(const Eigen::Vector2d& z_j, const Pose& T_b_ci,
                                                       const Pose& T_b_cj, const Eigen::Matrix2d& sqrt_info)
    : z_j_(z_j),
      R_b_ci_(T_b_ci.R()),
      R_b_cj_(T_b_cj.R()),
      p_b_ci_(T_b_ci.p),
      p_b_cj_(T_b_cj.p),
      sqrt_info_(sqrt_info) {}

bool AnchoredReprojectionFactor::Evaluate(double const* const* parameters, double* residuals,
                                          double** jacobians) const {
  const double* lm = parameters[2];
  const double rho = lm[2];
  if (!(std::abs(rho) > 1e-12)) return false;
  const Eigen::Vector3d h(lm[0], lm[1], 1.0);
  Eigen::Matrix<double, 2, 3> J_pci;  // ∂r/∂p_ci
  double* pose_jacobians[2] = {jacobians != nullptr ? jacobians[0] : nullptr,
                               jacobians != nullptr ? jacobians[1] : nullptr};
  if (!evaluateReprojection(h, rho, parameters[0], parameters[1], R_b_ci_, p_b_ci_, R_b_cj_, p_b_cj_, z_j_,
                            sqrt_info_, residuals, jacobians != nullptr ? pose_jacobians : nullptr,
                            jacobians != nullptr && jacobians[2] != nullptr ? &J_pci : nullptr)) {
    return false;
  }
  if (jacobians != nullptr && jacobians[2] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> J(jacobians[2]);
    const double ir = 1.0 / rho;
    Eigen::Matrix3d dp_dl;
    dp_dl << ir, 0.0, -lm[0] * ir * ir, 0.0, ir, -lm[1] * ir * ir, 0.0, 0.0, -ir * ir;
    J = J_pci * dp_dl;
  }
  return true;
}

bool AnchorObservationFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  Eigen::Map<Eigen::Vector2d> r(residuals);
  r = sqrt_info_ * (Eigen::Vector2d(parameters[0][0], parameters[0][1]) - h_i_);
  if (jacobians != nullptr && jacobians[0] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> J(jacobians[0]);
    J.leftCols<2>() = sqrt_info_;
    J.col(2).setZero();
  }
  return true;
}

AnchoredSameFrameFactor::AnchoredSameFrameFactor(const Eigen::Vector2d& z_2, const Pose& T_b_c1,
                                                 const Pose& T_b_c2, const Eigen::Matrix2d& sqrt_info)
    : z_2_(z_2), sqrt_info_(sqrt_info) {
  const Pose T_c2c1 = T_b_c2.inverse() * T_b_c1;
  R_c2c1_ = T_c2c1.R();
  p_c2c1_ = T_c2c1.p;
}

bool AnchoredSameFrameFactor::Evaluate(double const* const* parameters, double* residuals,
                                       double** jacobians) const {
  const double x = parameters[0][0], y = parameters[0][1], rho = parameters[0][2];
  if (!(std::abs(rho) > 1e-12)) return false;
  const Eigen::Vector3d p_c1 = Eigen::Vector3d(x, y, 1.0) / rho;
  const Eigen::Vector3d a = R_c2c1_ * p_c1 + p_c2c1_;
  if (!(std::abs(a.z()) > kMinProjectionDepth)) return false;
  Eigen::Map<Eigen::Vector2d> r(residuals);
  r = sqrt_info_ * (a.head<2>() / a.z() - z_2_);
  if (jacobians != nullptr && jacobians[0] != nullptr) {
    Eigen::Matrix3d dp_dl;
    dp_dl << 1.0 / rho, 0.0, -x / (rho * rho), 0.0, 1.0 / rho, -y / (rho * rho), 0.0, 0.0, -1.0 / (rho * rho);
    Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> J(jacobians[0]);
    J = sqrt_info_ * projectionJacobian(a) * R_c2c1_ * dp_dl;
  }
  return true;
}

}  // namespace msvio
