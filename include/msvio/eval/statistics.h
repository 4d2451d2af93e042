#pragma once
/// @file Summary statistics and chi-square quantiles used by the trajectory metrics.

#include <cstddef>
#include <vector>

namespace msvio::eval {

/// Summary of a set of non-negative errors (e.g. position error norms [m]).
struct ErrorStats {
  std::size_t count = 0;
  double rmse = 0.0;    ///< sqrt(mean(e^2))
  double mean = 0.0;
  double median = 0.0;  ///< middle value; mean of the two middle values for an even count
  double std = 0.0;     ///< population standard deviation sqrt(mean((e - mean)^2))
  double min = 0.0;
  double max = 0.0;
  double q1 = 0.0;      ///< 25 % quantile (linear interpolation between order statistics)
  double q3 = 0.0;      ///< 75 % quantile
};

/// Computes ErrorStats; `scratch` is reused to avoid an allocation per call (may be null).
ErrorStats computeStats(const std::vector<double>& values, std::vector<double>* scratch = nullptr);

/// Regularized lower incomplete gamma P(a, x) (series / continued fraction).
double regularizedGammaP(double a, double x);

/// Chi-square CDF with `dof` degrees of freedom.
double chiSquareCdf(double x, double dof);

/// Chi-square quantile: the x with chiSquareCdf(x, dof) = p, p in (0, 1) (bisection to 1e-12).
double chiSquareQuantile(double p, double dof);

}  // namespace msvio::eval
