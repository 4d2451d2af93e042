#pragma once
/// @file Prior on the IMU intrinsics block (thesis B.3.6, B.98), imu_intrinsics: full.
///
/// Residual r = diag(1/σ) (x − x̄) on x = [δl_a (6); δl_ω (9)], the correction of the nominal
/// intrinsics (sensors/imu_intrinsics.h, B.50-B.53); Jacobian diag(1/σ). σ per entry from the
/// options: scale σ on the diagonals of L_a and L_ω, misalignment σ off them (intrinsicsPriorSigma).
/// Departure from B.98, whose centre x̄ is the estimate at the beginning of each optimization (a
/// damping that would be counted again in every solve): like the other calibration priors it
/// enters the first window only, centred on the starting value, and the first marginalization
/// carries it into the marginalization prior (docs/backend.md, "IMU intrinsics").

#include <Eigen/Core>
#include <ceres/sized_cost_function.h>

#include "msvio/backend/factors/calibration_prior_options.h"
#include "msvio/sensors/imu_intrinsics.h"

namespace msvio {

/// σ of each entry of [δl_a; δl_ω]: prior_acc_scale / prior_gyro_scale on the diagonals of L_a /
/// L_ω, prior_acc_misalignment / prior_gyro_misalignment elsewhere.
ImuIntrinsicsVector intrinsicsPriorSigma(const OnlineCalibrationOptions& options);

class ImuIntrinsicsPriorFactor : public ceres::SizedCostFunction<kImuIntrinsicsDim, kImuIntrinsicsDim> {
 public:
  /// Prior centred on `mean` with per-entry σ (all positive).
  ImuIntrinsicsPriorFactor(const ImuIntrinsicsVector& mean, const ImuIntrinsicsVector& sigma)
      : mean_(mean), inv_sigma_(sigma.cwiseInverse()) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  ImuIntrinsicsVector mean_, inv_sigma_;
};

}  // namespace msvio
