#pragma once
/// @file The selection objective f(G) = log det(M_imu + Σ_{l ∈ G ∪ H} p_l Λ_l) (thesis 6.7, the
/// Jensen lower bound of the expected log-determinant 6.5-6.6) and its greedy maximization (Alg. 1).
///
/// The log-determinant comes from a Cholesky factor M = L Lᵀ (6.8)-(6.14). Two forms of a trail's
/// gain f(G ∪ {l}) − f(G), the same number up to rounding (tested):
///  - rank-k (any Λ_l = U Uᵀ): by the matrix determinant lemma log det(I_k + p Vᵀ V), V = L⁻¹ U
///    (one triangular solve, O(k d²), d = 3n); adding it is k rank-1 updates of L.
///  - structured (trailInformation's output, the factors of (6.18)-(6.21)): with P = M⁻¹, S = F P Fᵀ
///    (2m × 2m from the 3×3 blocks of P at the m visible keyframes) and A = I + p S,
///      gain = log det A + log det(Eᵀ A⁻¹ E) − log det(EᵀE),
///    because Λ_l = Fᵀ N Nᵀ F (N ⟂ range E) gives det(I + p Nᵀ S N) = det A · det(Q₁ᵀ A⁻¹ Q₁),
///    [N Q₁] orthogonal, Q₁ spanning E (Jacobi's complementary minor). That is a 2m × 2m Cholesky
///    instead of a 3n × k triangular solve, and no U. While M is still I/σ_imu² (no trail added),
///    A is block diagonal and the gain costs O(m). Adding such a trail forms p Λ_l from the blocks
///    into M and keeps P = (M + p Λ_l)⁻¹ by the Woodbury identity: with Y = P F̃ᵀ (d × 2m) and the
///    gain's A, P ← P − p Y Q Yᵀ, Q = A⁻¹ − A⁻¹E (EᵀA⁻¹E)⁻¹ EᵀA⁻¹ = T Tᵀ of rank 2m − 3, one
///    downdate P ← P − Z Zᵀ (O(d² m), not the d³/2 of refactoring and inverting M); the factor L
///    of M is formed again only when asked for (value(), the rank-k form). Below d = 24 M is
///    refactored instead (cheaper there) and P recomputed before the next gain.
///    Pose states (TrailInformation::block = 6): F_k becomes F̃_k = [F_k, Fr_k] (2×6) against the
///    6×6 blocks of P, E is still −[F_1; …; F_m]; while M is the diagonal M_imu of poses(), A is
///    block diagonal as in the isotropic case.
/// Neither form inverts anything per candidate beyond a 3×3 or 2×2 block.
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
  /// Pose states (information_gain.h): M_imu over `keyframes` blocks [p_k; θ_k], diagonal with
  /// I / σ_p² on the positions (6.3) and I / σ_r² on the attitudes [σ_p in m, σ_r in rad].
  static LogdetObjective poses(int keyframes, double sigma_p_m, double sigma_r_rad);

  bool ok() const {
    ensureFactor();
    return ok_;
  }
  int dim() const { return static_cast<int>(L_.rows()); }
  /// log det M = 2 Σ log l_ii (6.14).
  double value() const;
  /// Rank-k form: f(G ∪ {l}) − f(G) for Λ_l = U Uᵀ weighted by p (6.7); ≥ 0. Rows of U before
  /// `first_row` must be zero (they are skipped: with L lower triangular, L⁻¹U keeps them zero).
  double gain(const Eigen::MatrixXd& U, double p, int first_row = 0) const;
  /// Rank-k form: M ← M + p U Uᵀ (rank-k Cholesky update), rows before first_row zero as for gain().
  void add(const Eigen::MatrixXd& U, double p, int first_row = 0);
  /// The gain of trail information t weighted by p: the structured form when t has its blocks
  /// (t.structured()), else the rank-k form of t.U.
  double gain(const TrailInformation& t, double p) const;
  /// M ← M + p Λ_t, structured or rank-k as gain().
  void add(const TrailInformation& t, double p);
  /// The current M (for tests).
  Eigen::MatrixXd matrix() const { return M_.selfadjointView<Eigen::Lower>(); }

 private:
  void refreshCovariance() const;
  /// Below this state size a structured add() refactors M instead of downdating P (measured with
  /// bench_selection: at d = 15 the refactorization is faster, at d = 30 and 60 the downdate).
  static constexpr int kMinDowndateDim = 24;
  /// L_ ← chol(M_) when a structured add() left it stale (it keeps P = M⁻¹ current instead).
  void ensureFactor() const;
  /// P ← (M + p Λ_t)⁻¹ from P = M⁻¹ (F: t's 2 × S blocks [F_k, Fr_k]); false (P untouched) when
  /// A = I + p F P Fᵀ is not numerically positive definite.
  template <int S>
  bool downdateCovariance(const TrailInformation& t, const Eigen::Matrix<double, 2, S>* F, double p);

  mutable Eigen::MatrixXd L_;  ///< lower Cholesky factor of M (6.8) while L_valid_; upper triangle unused
  mutable bool L_valid_ = true;
  Eigen::MatrixXd M_;  ///< M itself (its lower triangle; the upper is stale after the first add)
  double isotropic_ = 0.0;  ///< c > 0 while M = I / c exactly (nothing added yet), else 0
  Eigen::VectorXd diagonal_inv_;  ///< 1 / M_ii while M is diagonal (nothing added yet), else empty
  mutable bool ok_ = false;
  mutable bool P_valid_ = false;
  mutable Eigen::MatrixXd P_, W_;      // M⁻¹ and L⁻ᵀ (structured gain)
  mutable Eigen::VectorXd inv_diag_;   // 1 / l_ii
  mutable Eigen::VectorXd R_;          // workspace: the gain's P F_bᵀ columns
  mutable Eigen::MatrixXd V_, C_;      // rank-k gain workspaces
  mutable Eigen::MatrixXd A_;          // workspace: the gain's [A, E; Eᵀ, 0], refreshCovariance's W
  Eigen::MatrixXd Y_, Z_, T_, Tr_;     // workspaces of downdateCovariance
  std::vector<double> scratch_;        // workspace of downdateCovariance
  mutable std::vector<Eigen::Matrix<double, 2, 6>> Ft_;  // workspace: [F_k, Fr_k] of pose states
  std::vector<Eigen::Matrix3d> J_;                      // workspaces of add(): F_kᵀF_k,
  std::vector<Eigen::Matrix<double, 6, 3>> K_;          // and F̃_kᵀF_k of pose states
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
/// Each candidate's gain takes the structured form when it has its blocks (LogdetObjective::gain).
GreedyResult greedySelect(LogdetObjective objective, const std::vector<TrailInformation>& candidates,
                          const std::vector<double>& weights, int count, bool lazy);

}  // namespace msvio::selection
