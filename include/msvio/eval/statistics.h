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

/// Effective number of independent samples of a time-ordered series, N / (1 + 2 Σ_k ρ_k), with
/// the autocorrelations ρ_k summed in adjacent pairs until a pair's sum turns negative (Geyer's
/// initial positive sequence). A VIO error is a random walk in time, so its per-pose NEES values
/// are far from independent. Every lag's autocorrelation from one FFT (O(N log N)). Clamped to
/// [1, N]; N for fewer than 4 samples or a constant series.
double effectiveSampleSize(const std::vector<double>& series);

}  // namespace msvio::eval
