#pragma once
/// @file The selection objective f(G) = log det(M_imu + Σ_{l ∈ G ∪ H} p_l Λ_l) (thesis 6.7, the
/// Jensen lower bound of the expected log-determinant 6.5-6.6) and its greedy maximization (Alg. 1).
///
/// The log-determinant comes from a Cholesky factor M = L Lᵀ (6.8)-(6.14) that is kept up to date:
/// adding a trail with Λ_l = U Uᵀ (information_gain.h) is a rank-k update of L (k rank-1 updates,
/// O(k d²), d = 3n), and the gain of a candidate is, by the matrix determinant lemma,
///   f(G ∪ {l}) − f(G) = log det(I_k + p_l Vᵀ V),  V = L⁻¹ U  (one triangular solve),
/// so no inverse of M is ever formed and each candidate costs O(k d²).
/// Greedy (Alg. 1) rescans every candidate per pick. Lazy greedy keeps each candidate's last gain
/// as an upper bound of its current one (f is submodular: the Λ_l are positive semi-definite) and
/// re-evaluates only those whose bound reaches the best fresh gain (minus a rounding tolerance);
/// with the same tie rule (equal gains: the lower candidate index) both pick the same trails.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "msvio/selection/information_gain.h"

namespace msvio::selection {

class LogdetObjective {
 public:
  /// Starts from M_imu = I / σ_imu² over `dim` coordinates (6.3) [σ in m].
  LogdetObjective(int dim, double sigma_imu_m);
  /// Starts from a positive definite M (ok() false if it is not).
  explicit LogdetObjective(const Eigen::MatrixXd& M);

  bool ok() const { return ok_; }
  int dim() const { return static_cast<int>(L_.rows()); }
  /// log det M = 2 Σ log l_ii (6.14).
  double value() const;
  /// f(G ∪ {l}) − f(G) for Λ_l = U Uᵀ weighted by p (6.7); ≥ 0. Rows of U before `first_row` must
  /// be zero (they are skipped: with L lower triangular, L⁻¹U keeps them zero).
  double gain(const Eigen::MatrixXd& U, double p, int first_row = 0) const;
  /// M ← M + p U Uᵀ (rank-k Cholesky update), rows before first_row zero as for gain().
  void add(const Eigen::MatrixXd& U, double p, int first_row = 0);
  /// The current M = L Lᵀ (for tests).
  Eigen::MatrixXd matrix() const;

 private:
  Eigen::MatrixXd L_;  ///< lower Cholesky factor of M (6.8); the upper triangle is unused
  bool ok_ = false;
  mutable Eigen::MatrixXd V_, C_;  // gain() workspaces
};

/// The result of a greedy selection.
struct GreedyResult {
  std::vector<size_t> chosen;  ///< candidate indices in pick order
  std::vector<double> gains;   ///< f increase of each pick
  double value = 0.0;          ///< f(G ∪ H) after the last pick
  long evaluations = 0;        ///< gain() calls (lazy greedy's saving)
};

/// Picks min(count, candidates) of `candidates` (weights p_l, same size) maximizing f starting from
/// `objective` (which holds M_imu + Σ_H p_l Λ_l): Alg. 1 (lazy = false) or lazy greedy (true), the
/// same picks either way. Equal gains go to the lower index: order candidates by preference.
GreedyResult greedySelect(LogdetObjective objective, const std::vector<TrailInformation>& candidates,
                          const std::vector<double>& weights, int count, bool lazy);

}  // namespace msvio::selection
