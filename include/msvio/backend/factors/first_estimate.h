#pragma once
/// @file First-estimate Jacobians for the states held by a marginalization prior.
///
/// A marginalization prior is linear in the tangent space at its linearization point x̂ (3.202).
/// If the factors that share its states are relinearized at later estimates, the window's
/// linearized system gains information along directions that are unobservable (global position
/// and yaw, 4.2): the estimator becomes overconfident there (docs/backend.md, "Consistency").
/// First-estimate Jacobians (Huang et al.; as in OpenVINS and Basalt) evaluate every Jacobian with
/// respect to such a state at x̂, while the residual is still evaluated at the current estimate.
///
/// FirstEstimateCostFunction wraps a cost function: the residual comes from the current parameter
/// values, the Jacobians from the values with the given blocks replaced by their x̂.

#include <memory>
#include <vector>

#include <ceres/cost_function.h>

namespace msvio {

class FirstEstimateCostFunction : public ceres::CostFunction {
 public:
  /// `first_estimates[i]`: x̂ of parameter block i (ambient, same size), or nullptr to linearize
  /// that block at its current value. The pointed-to values must outlive this object.
  FirstEstimateCostFunction(std::unique_ptr<ceres::CostFunction> inner, std::vector<const double*> first_estimates);

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  std::unique_ptr<ceres::CostFunction> inner_;
  std::vector<const double*> first_estimates_;
};

}  // namespace msvio
