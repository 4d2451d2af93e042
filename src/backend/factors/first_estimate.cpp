#include "msvio/backend/factors/first_estimate.h"

namespace msvio {

FirstEstimateCostFunction::FirstEstimateCostFunction(std::unique_ptr<ceres::CostFunction> inner,
                                                     std::vector<const double*> first_estimates)
    : inner_(std::move(inner)), first_estimates_(std::move(first_estimates)) {
  set_num_residuals(inner_->num_residuals());
  *mutable_parameter_block_sizes() = inner_->parameter_block_sizes();
  first_estimates_.resize(inner_->parameter_block_sizes().size(), nullptr);
}

bool FirstEstimateCostFunction::Evaluate(double const* const* parameters, double* residuals,
                                         double** jacobians) const {
  if (!inner_->Evaluate(parameters, residuals, nullptr)) return false;
  if (jacobians == nullptr) return true;
  // Small fixed-size scratch: the factors here have at most a handful of blocks and 15 residuals;
  // the prior factor is never wrapped.
  constexpr size_t kMaxBlocks = 8;
  constexpr int kMaxResiduals = 32;
  const size_t n = first_estimates_.size();
  if (n > kMaxBlocks || num_residuals() > kMaxResiduals) return false;
  const double* at[kMaxBlocks];
  for (size_t i = 0; i < n; ++i) at[i] = first_estimates_[i] != nullptr ? first_estimates_[i] : parameters[i];
  double scratch[kMaxResiduals];
  return inner_->Evaluate(at, scratch, jacobians);
}

}  // namespace msvio
