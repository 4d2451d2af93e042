#include "msvio/eval/statistics.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>

#include <unsupported/Eigen/FFT>

namespace msvio::eval {

ErrorStats computeStats(const std::vector<double>& values, std::vector<double>* scratch) {
  ErrorStats st;
  st.count = values.size();
  if (values.empty()) return st;
  double sum = 0.0;
  double sum_sq = 0.0;
  st.min = std::numeric_limits<double>::infinity();
  st.max = -std::numeric_limits<double>::infinity();
  for (double v : values) {
    sum += v;
    sum_sq += v * v;
    st.min = std::min(st.min, v);
    st.max = std::max(st.max, v);
  }
  const double n = static_cast<double>(values.size());
  st.mean = sum / n;
  st.rmse = std::sqrt(sum_sq / n);
  double var = 0.0;
  for (double v : values) var += (v - st.mean) * (v - st.mean);
  st.std = std::sqrt(var / n);
  // Order statistics by selection (O(n)) instead of a full sort: the quantiles need at most
  // six order statistics.
  std::vector<double> local;
  std::vector<double>& s = scratch != nullptr ? *scratch : local;
  s.assign(values.begin(), values.end());
  auto quantile = [&s](double p) {
    const double h = p * static_cast<double>(s.size() - 1);
    const auto lo = static_cast<std::size_t>(std::floor(h));
    std::nth_element(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(lo), s.end());
    const double a = s[lo];
    if (lo + 1 >= s.size() || h == static_cast<double>(lo)) return a;
    // The next order statistic is the minimum of the upper part after nth_element.
    const double b = *std::min_element(s.begin() + static_cast<std::ptrdiff_t>(lo) + 1, s.end());
    return a + (h - static_cast<double>(lo)) * (b - a);
  };
  st.median = quantile(0.5);
  st.q1 = quantile(0.25);
  st.q3 = quantile(0.75);
  return st;
}

double regularizedGammaP(double a, double x) {
  if (x <= 0.0) return 0.0;
  const double log_prefactor = a * std::log(x) - x - std::lgamma(a);
  if (x < a + 1.0) {
    // Series P = e^{-x} x^a / Γ(a+1) Σ x^n / ((a+1)...(a+n)).
    double term = 1.0 / a;
    double sum = term;
    for (int n = 1; n < 100000; ++n) {
      term *= x / (a + n);
      sum += term;
      if (std::fabs(term) < std::fabs(sum) * 1e-16) break;
    }
    return std::min(1.0, sum * std::exp(log_prefactor));
  }
  // Continued fraction for Q = 1 - P (modified Lentz).
  const double tiny = 1e-300;
  double b = x + 1.0 - a;
  double c = 1.0 / tiny;
  double d = 1.0 / b;
  double h = d;
  for (int i = 1; i < 100000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::fabs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::fabs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::fabs(delta - 1.0) < 1e-16) break;
  }
  return std::max(0.0, 1.0 - std::exp(log_prefactor) * h);
}

double chiSquareCdf(double x, double dof) { return regularizedGammaP(0.5 * dof, 0.5 * x); }

double chiSquareQuantile(double p, double dof) {
  double lo = 0.0;
  double hi = std::max(1.0, dof);
  while (chiSquareCdf(hi, dof) < p) hi *= 2.0;
  for (int i = 0; i < 200 && hi - lo > 1e-12 * std::max(1.0, hi); ++i) {
    const double mid = 0.5 * (lo + hi);
    (chiSquareCdf(mid, dof) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double effectiveSampleSize(const std::vector<double>& x) {
  const std::size_t n = x.size();
  if (n < 4) return static_cast<double>(n);
  double mean = 0.0;
  for (double v : x) mean += v;
  mean /= static_cast<double>(n);
  // Autocovariance sums c_k = Σ_i (x_i − m)(x_{i+k} − m) of every lag at once: the inverse FFT of
  // the power spectrum of the series zero-padded to ≥ 2n (no circular wrap), O(n log n).
  std::size_t m = 1;
  while (m < 2 * n) m <<= 1;
  std::vector<double> padded(m, 0.0);
  for (std::size_t i = 0; i < n; ++i) padded[i] = x[i] - mean;
  Eigen::FFT<double> fft;
  std::vector<std::complex<double>> spectrum;
  fft.fwd(spectrum, padded);
  for (std::complex<double>& z : spectrum) z = std::norm(z);
  std::vector<double> c;
  fft.inv(c, spectrum);
  const double c0 = c[0];
  if (!(c0 > 1e-12 * static_cast<double>(n) * (1.0 + mean * mean))) return static_cast<double>(n);
  double sum = 0.0;  // Σ_{k ≥ 1} ρ_k, adjacent pairs while their sum is positive
  for (std::size_t k = 1; k + 1 < n; k += 2) {
    const double pair = (c[k] + c[k + 1]) / c0;
    if (pair < 0.0) break;
    sum += pair;
  }
  return std::clamp(static_cast<double>(n) / (1.0 + 2.0 * sum), 1.0, static_cast<double>(n));
}

}  // namespace msvio::eval
