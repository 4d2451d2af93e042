#pragma once
/// @file Priors on the online calibration blocks (calibration_prior_options.h): a 6-DOF prior on
/// a camera extrinsic T_ic = [p_c, q_c] and a 1-D prior on a time offset d.
///   r_ext = [ (p_c − p̄_c) / σ_p ;  Log(q̄_c⁻¹ q_c) / σ_θ ],   ∂r_θ/∂δθ = J_r⁻¹(r_θ σ_θ) / σ_θ
///   r_d   = (d − d̄) / σ_d
/// (right perturbation, manifold.h).

#include <Eigen/Core>
#include <ceres/sized_cost_function.h>

#include "msvio/core/pose.h"

namespace msvio {

class ExtrinsicPriorFactor : public ceres::SizedCostFunction<6, 7> {
 public:
  ExtrinsicPriorFactor(const Pose& mean, double sigma_translation_m, double sigma_rotation_rad);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Eigen::Vector3d p_;
  Eigen::Quaterniond q_;
  double inv_sigma_p_, inv_sigma_r_;
};

/// r = (s − s̄) / σ on a 3-vector (the accelerometer scale correction).
class ScalePriorFactor : public ceres::SizedCostFunction<3, 3> {
 public:
  ScalePriorFactor(const Eigen::Vector3d& mean, double sigma) : mean_(mean), inv_sigma_(1.0 / sigma) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Eigen::Vector3d mean_;
  double inv_sigma_;
};

class TimeOffsetPriorFactor : public ceres::SizedCostFunction<1, 1> {
 public:
  TimeOffsetPriorFactor(double mean_s, double sigma_s) : mean_(mean_s), inv_sigma_(1.0 / sigma_s) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  double mean_, inv_sigma_;
};

}  // namespace msvio
