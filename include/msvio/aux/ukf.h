#pragma once
/// @file A discrete-time unscented Kalman filter (thesis 4.3.3, [36]) on a Euclidean state, the
/// filter of the auxiliary estimator (aux/aux_estimator.h).
///
/// Sigma points: the scaled unscented transform (van der Merwe) with L = n + n_w dimensions in the
/// prediction (the state augmented with the process noise w ~ N(0, Q), so that noise entering the
/// model non-additively — Δt·R(φ,θ)·n_a in (4.40) — is transformed exactly), L = n in a correction:
///   λ = α²(L + κ) − L,   X_0 = x̄,   X_{±i} = x̄ ± [√((L + λ) P)]_i   (Cholesky column i),
///   W_0^m = λ/(L + λ),   W_0^c = W_0^m + 1 − α² + β,   W_i^m = W_i^c = 1/(2(L + λ)).
/// Prediction: x̄' = Σ W^m f(X), P' = Σ W^c (f(X) − x̄')(f(X) − x̄')ᵀ.
/// Correction with additive noise v ~ N(0, R) on z = h(x) + v:
///   ẑ = Σ W^m h(X),  S = Σ W^c (h(X) − ẑ)(·)ᵀ + R,  C = Σ W^c (X − x̄)(h(X) − ẑ)ᵀ,
///   K = C S⁻¹,  x̄ ← x̄ + K (z − ẑ),  P ← P − K S Kᵀ.
/// For linear f and h the transform is exact, so the filter equals the linear Kalman filter
/// (tested: tests/aux/test_ukf.cpp).

#include <Eigen/Core>
#include <functional>

#include "msvio/core/params.h"
#include "msvio/core/status.h"

namespace msvio {

/// Parameters of the scaled unscented transform.
struct UnscentedOptions {
  double alpha = 0.5;  ///< spread of the sigma points around the mean [-]
  double beta = 2.0;   ///< prior knowledge of the distribution (2: Gaussian) [-]
  double kappa = 0.0;  ///< secondary scaling [-]

  template <class V>
  void visitFields(V& v) {
    v("alpha", alpha, "[-] unscented transform spread", Constraint::range(1e-3, 1.0));
    v("beta", beta, "[-] unscented transform prior (2 for a Gaussian)", Constraint::nonNegative());
    v("kappa", kappa, "[-] unscented transform secondary scaling", Constraint::range(0.0, 10.0));
  }
};

class UnscentedKalmanFilter {
 public:
  /// f(x, w): the state at the next step from the state x and a process-noise sample w.
  using Process = std::function<Eigen::VectorXd(const Eigen::VectorXd& x, const Eigen::VectorXd& w)>;
  /// h(x): the predicted measurement.
  using Measurement = std::function<Eigen::VectorXd(const Eigen::VectorXd& x)>;

  explicit UnscentedKalmanFilter(const UnscentedOptions& options = {}) : options_(options) {}

  /// Starts the filter at mean x0 with covariance P0 (symmetric positive definite).
  void reset(const Eigen::VectorXd& x0, const Eigen::MatrixXd& P0);
  bool initialized() const { return x_.size() > 0; }

  /// Prediction through f with process noise w ~ N(0, Q) (Q: n_w × n_w, n_w ≥ 0). Fails (and
  /// leaves the filter unchanged) when the augmented covariance is not positive definite.
  Status predict(const Process& f, const Eigen::MatrixXd& Q);

  /// Correction with z = h(x) + v, v ~ N(0, R). `mahalanobis2` (optional) receives
  /// (z − ẑ)ᵀ S⁻¹ (z − ẑ) before the update. When it exceeds `gate` (> 0) the update is skipped
  /// and false is returned; gate ≤ 0: never skipped.
  bool update(const Measurement& h, const Eigen::VectorXd& z, const Eigen::MatrixXd& R, double gate = 0.0,
              double* mahalanobis2 = nullptr);

  const Eigen::VectorXd& mean() const { return x_; }
  const Eigen::MatrixXd& covariance() const { return P_; }
  /// Overwrites the mean (e.g. a clamp); the covariance is kept.
  void setMean(const Eigen::VectorXd& x) { x_ = x; }

 private:
  /// Sigma points (columns) of N(mean, cov) and their weights.
  bool sigmaPoints(const Eigen::VectorXd& mean, const Eigen::MatrixXd& cov, Eigen::MatrixXd& X,
                   Eigen::VectorXd& wm, Eigen::VectorXd& wc) const;

  UnscentedOptions options_;
  Eigen::VectorXd x_;
  Eigen::MatrixXd P_;
};

}  // namespace msvio
