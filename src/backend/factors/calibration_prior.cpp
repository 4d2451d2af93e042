#include "msvio/backend/factors/calibration_prior.h"

#include "msvio/backend/manifold.h"
#include "msvio/core/so3.h"

namespace msvio {

ExtrinsicPriorFactor::ExtrinsicPriorFactor(const Pose& mean, double sigma_translation_m, double sigma_rotation_rad)
    : p_(mean.p),
      q_(mean.q.normalized()),
      inv_sigma_p_(1.0 / sigma_translation_m),
      inv_sigma_r_(1.0 / sigma_rotation_rad) {}

bool ExtrinsicPriorFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const double* x = parameters[0];
  const Eigen::Quaterniond q = Eigen::Map<const Eigen::Quaterniond>(x + 3).normalized();
  const Eigen::Vector3d th = logQuat(q_.conjugate() * q);
  Eigen::Map<Eigen::Matrix<double, 6, 1>> r(residuals);
  r.head<3>() = inv_sigma_p_ * (Eigen::Vector3d(x[0], x[1], x[2]) - p_);
  r.tail<3>() = inv_sigma_r_ * th;
  if (jacobians != nullptr && jacobians[0] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> J(jacobians[0]);
    J.setZero();
    J.block<3, 3>(0, 0) = inv_sigma_p_ * Eigen::Matrix3d::Identity();
    const Eigen::Matrix3d J_th = inv_sigma_r_ * rightJacobianInverse(th);
    ambientFromTangent<3>(J_th, q, J.block<3, 4>(3, 3));
  }
  return true;
}

bool ScalePriorFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  Eigen::Map<Eigen::Vector3d>{residuals} = inv_sigma_ * (Eigen::Map<const Eigen::Vector3d>(parameters[0]) - mean_);
  if (jacobians != nullptr && jacobians[0] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>{jacobians[0]} = inv_sigma_ * Eigen::Matrix3d::Identity();
  }
  return true;
}

bool TimeOffsetPriorFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  residuals[0] = inv_sigma_ * (parameters[0][0] - mean_);
  if (jacobians != nullptr && jacobians[0] != nullptr) jacobians[0][0] = inv_sigma_;
  return true;
}

}  // namespace msvio
