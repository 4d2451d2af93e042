#pragma once
// Internal: per-axis RMSE and the NEES with a diagonal covariance (per-axis σ), shared by the
// state comparison (states.h) and the calibration comparison (calibration.h).

#include <cmath>
#include <vector>

#include <Eigen/Core>

namespace msvio::eval {

/// sqrt(mean_i e_i²) per axis; zero for an empty series.
inline Eigen::Vector3d rmsePerAxis(const std::vector<Eigen::Vector3d>& errors) {
  Eigen::Vector3d sq = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& e : errors) sq += e.cwiseAbs2();
  return errors.empty() ? sq : (sq / static_cast<double>(errors.size())).cwiseSqrt();
}

/// ε = Σ_{k < axes} (e_k / σ_k)² (H.5 with a diagonal covariance); NaN unless every σ_k with
/// k < axes is finite and positive (a block that is not estimated, or has no covariance).
inline double diagonalNees(const Eigen::Vector3d& e, const Eigen::Vector3d& sigma, int axes) {
  const auto s = sigma.head(axes).array();
  if (!s.isFinite().all() || !(s > 0).all()) return std::nan("");
  return e.head(axes).cwiseQuotient(sigma.head(axes)).squaredNorm();
}

}  // namespace msvio::eval
