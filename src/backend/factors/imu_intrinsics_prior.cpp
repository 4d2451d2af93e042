#include "msvio/backend/factors/imu_intrinsics_prior.h"

namespace msvio {

ImuIntrinsicsVector intrinsicsPriorSigma(const OnlineCalibrationOptions& options) {
  // Diagonal entries of L_a in l_a (B.50): xx, yy, zz = 0, 2, 5; of L_ω in l_ω (B.51): 0, 4, 8.
  ImuIntrinsicsVector sigma;
  sigma.head<kAccIntrinsicsDim>().setConstant(options.prior_acc_misalignment);
  sigma.tail<kGyroIntrinsicsDim>().setConstant(options.prior_gyro_misalignment);
  for (const int i : {0, 2, 5}) sigma(i) = options.prior_acc_scale;
  for (const int i : {0, 4, 8}) sigma(kAccIntrinsicsDim + i) = options.prior_gyro_scale;
  return sigma;
}

bool ImuIntrinsicsPriorFactor::Evaluate(double const* const* parameters, double* residuals,
                                        double** jacobians) const {
  // (B.98) with r weighted by the diagonal square-root information.
  const Eigen::Map<const ImuIntrinsicsVector> x(parameters[0]);
  Eigen::Map<ImuIntrinsicsVector>{residuals} = inv_sigma_.cwiseProduct(x - mean_);
  if (jacobians != nullptr && jacobians[0] != nullptr) {
    using Jacobian = Eigen::Matrix<double, kImuIntrinsicsDim, kImuIntrinsicsDim, Eigen::RowMajor>;
    Eigen::Map<Jacobian>{jacobians[0]} = inv_sigma_.asDiagonal();
  }
  return true;
}

}  // namespace msvio
