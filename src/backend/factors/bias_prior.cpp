#include "msvio/backend/factors/bias_prior.h"

#include <Eigen/Core>

namespace msvio {

BiasPriorFactor::BiasPriorFactor(const Eigen::Vector3d& b_a0, const Eigen::Vector3d& b_w0,
                                 const BiasPriorOptions& options)
    : b_a0_(b_a0), b_w0_(b_w0), w_a_(1.0 / options.sigma_acc_bias), w_w_(1.0 / options.sigma_gyro_bias) {}

bool BiasPriorFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  Eigen::Map<const Eigen::Matrix<double, 9, 1>> sb(parameters[0]);
  Eigen::Map<Eigen::Matrix<double, 6, 1>> r(residuals);
  r.head<3>() = w_a_ * (sb.segment<3>(3) - b_a0_);
  r.tail<3>() = w_w_ * (sb.segment<3>(6) - b_w0_);
  if (jacobians != nullptr && jacobians[0] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 6, 9, Eigen::RowMajor>> J(jacobians[0]);
    J.setZero();
    J.block<3, 3>(0, 3).diagonal().setConstant(w_a_);
    J.block<3, 3>(3, 6).diagonal().setConstant(w_w_);
  }
  return true;
}

}  // namespace msvio
