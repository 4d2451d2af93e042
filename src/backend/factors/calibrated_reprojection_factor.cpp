#include "msvio/backend/factors/calibrated_reprojection_factor.h"

#include <cmath>

#include "msvio/backend/factors/reprojection_factor.h"
#include "msvio/backend/manifold.h"
#include "msvio/core/so3.h"

namespace msvio {

CalibratedReprojectionFactor::CalibratedReprojectionFactor(const Eigen::Vector2d& z_j, const Eigen::Vector2d& v_j,
                                                           double d_j, const Pose& T_ic,
                                                           const Eigen::Matrix2d& sqrt_info, CalibrationBlocks blocks)
    : z_j_(z_j), v_j_(v_j), d_j_(d_j), sqrt_info_(sqrt_info), blocks_(blocks) {
  const Eigen::Quaterniond q = T_ic.q.normalized();
  const double v[7] = {T_ic.p.x(), T_ic.p.y(), T_ic.p.z(), q.x(), q.y(), q.z(), q.w()};
  std::copy(v, v + 7, T_ic_);
  set_num_residuals(2);
  auto* sizes = mutable_parameter_block_sizes();
  *sizes = {7, 7, 3};
  if (blocks_.extrinsic) sizes->push_back(7);
  if (blocks_.time_offset) sizes->push_back(1);
}

bool CalibratedReprojectionFactor::Evaluate(double const* const* parameters, double* residuals,
                                            double** jacobians) const {
  const int extrinsic_block = blocks_.extrinsic ? 3 : -1;
  const int offset_block = blocks_.time_offset ? (blocks_.extrinsic ? 4 : 3) : -1;
  const double* lm = parameters[2];
  const double* T_ic = extrinsic_block >= 0 ? parameters[extrinsic_block] : T_ic_;
  const double d = offset_block >= 0 ? parameters[offset_block][0] : d_j_;
  const double rho = lm[2];
  if (!(std::abs(rho) > 1e-12)) return false;
  const Eigen::Quaterniond q_c = Eigen::Map<const Eigen::Quaterniond>(T_ic + 3).normalized();
  const Eigen::Matrix3d R_c = q_c.toRotationMatrix();
  const Eigen::Vector3d p_c(T_ic[0], T_ic[1], T_ic[2]);
  const Eigen::Vector2d z_shifted = z_j_ - (d - d_j_) * v_j_;  // (E.20)
  const Eigen::Vector3d h(lm[0], lm[1], 1.0);
  const bool want = jacobians != nullptr;
  double* pose_jacobians[2] = {want ? jacobians[0] : nullptr, want ? jacobians[1] : nullptr};
  Eigen::Matrix<double, 2, 3> J_pci;
  if (!evaluateReprojection(h, rho, parameters[0], parameters[1], R_c, p_c, R_c, p_c, z_shifted, sqrt_info_,
                            residuals, want ? pose_jacobians : nullptr, want ? &J_pci : nullptr)) {
    return false;
  }
  if (!want) return true;
  if (jacobians[2] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> J(jacobians[2]);
    const double ir = 1.0 / rho;
    Eigen::Matrix3d dp_dl;
    dp_dl << ir, 0.0, -lm[0] * ir * ir, 0.0, ir, -lm[1] * ir * ir, 0.0, 0.0, -ir * ir;
    J = J_pci * dp_dl;
  }
  if (extrinsic_block >= 0 && jacobians[extrinsic_block] != nullptr) {
    const double* pose_i = parameters[0];
    const double* pose_j = parameters[1];
    const Eigen::Matrix3d R_i = Eigen::Map<const Eigen::Quaterniond>(pose_i + 3).normalized().toRotationMatrix();
    const Eigen::Matrix3d R_j = Eigen::Map<const Eigen::Quaterniond>(pose_j + 3).normalized().toRotationMatrix();
    const Eigen::Vector3d p_i(pose_i[0], pose_i[1], pose_i[2]), p_j(pose_j[0], pose_j[1], pose_j[2]);
    const Eigen::Vector3d p_ci = h / rho;
    const Eigen::Matrix3d R_ji = R_j.transpose() * R_i;
    const Eigen::Vector3d a = R_c.transpose() * (R_j.transpose() * (R_i * (R_c * p_ci + p_c) + p_i - p_j) - p_c);
    const Eigen::Matrix<double, 2, 3> S_dz = sqrt_info_ * projectionJacobian(a);
    const Eigen::Matrix3d M = R_c.transpose() * R_ji * R_c;
    Eigen::Map<Eigen::Matrix<double, 2, 7, Eigen::RowMajor>> J(jacobians[extrinsic_block]);
    J.leftCols<3>() = S_dz * R_c.transpose() * (R_ji - Eigen::Matrix3d::Identity());  // (E.1)
    const Eigen::Matrix<double, 2, 3> J_th = S_dz * (skew(a) - M * skew(p_ci));
    ambientFromTangent<2>(J_th, q_c, J.rightCols<4>());
  }
  if (offset_block >= 0 && jacobians[offset_block] != nullptr) {
    Eigen::Map<Eigen::Vector2d>{jacobians[offset_block]} = sqrt_info_ * v_j_;  // (E.24)
  }
  return true;
}

bool TimeShiftedAnchorFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const double d = parameters[1][0];
  Eigen::Map<Eigen::Vector2d> r(residuals);
  r = sqrt_info_ * (Eigen::Vector2d(parameters[0][0], parameters[0][1]) - (h_i_ - (d - d_i_) * v_i_));  // (E.19)
  if (jacobians != nullptr) {
    if (jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> J(jacobians[0]);
      J.leftCols<2>() = sqrt_info_;
      J.col(2).setZero();
    }
    if (jacobians[1] != nullptr) Eigen::Map<Eigen::Vector2d>{jacobians[1]} = sqrt_info_ * v_i_;
  }
  return true;
}

}  // namespace msvio
