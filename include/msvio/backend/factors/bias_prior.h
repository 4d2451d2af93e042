#pragma once
/// @file Prior on the IMU biases of the first window keyframe.
///
/// Not in the thesis: its gauge prior (4.2.3) fixes position and yaw only, and in a short first
/// window with little rotation the accelerometer bias and the tilt are nearly interchangeable
/// (a tilt δθ leaks g·δθ into the specific force, exactly like a bias). Simulated flights showed
/// the first window settling several degrees off in tilt with a compensating bias, and the
/// marginalization prior then carried that error with a confident covariance for seconds. A prior
/// with the sensor's turn-on bias spread (σ_ba, σ_bω) removes the ambiguity the way a datasheet
/// would (docs/backend.md, "Consistency"). Like the gauge prior it is used until the first
/// marginalization, which carries it into the marginalization prior.
///
/// Residual r = [(b_a − b_a0)/σ_ba ; (b_ω − b_ω0)/σ_bω] on the speed-and-bias block
/// [v (3), b_a (3), b_ω (3)]; Jacobian: zero for v, diag(1/σ) for the biases.

#include <Eigen/Core>
#include <ceres/sized_cost_function.h>

#include "msvio/backend/factors/bias_prior_options.h"

namespace msvio {

class BiasPriorFactor : public ceres::SizedCostFunction<6, 9> {
 public:
  /// Prior centred on (b_a0, b_ω0); both σ must be positive.
  BiasPriorFactor(const Eigen::Vector3d& b_a0, const Eigen::Vector3d& b_w0, const BiasPriorOptions& options);

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Eigen::Vector3d b_a0_, b_w0_;
  double w_a_, w_w_;  // 1/σ
};

}  // namespace msvio
