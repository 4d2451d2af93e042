#pragma once
/// @file Marginalization as pure functions over a linear system (thesis 3.6, 3.182-3.209).
///
/// Steps (3.6.4):
///  1. Stack the Jacobian J and residual r of every factor touching a marginalized block, in tangent
///     coordinates and with robust losses applied (MarginalizationBuilder), marginalized blocks first.
///  2. H = J^T J, b = J^T r (3.205)-(3.206).
///  3. Schur complement (3.188)-(3.189): Ã = H_rr − H_rm H_mm^+ H_mr, b̃ = b_r − H_rm H_mm^+ b_m, with
///     H_mm^+ the eigenvalue-thresholded pseudo-inverse (an unconstrained inverse depth does not break it).
///  4. Ã = V D V^T (3.191)-(3.194); keep the eigenvalues λ > ε (3.207)-(3.208):
///     J_p = D^½ V^T, r_0 = D^-½ V^T b̃, so that ½|r_0 + J_p δx|² = ½ δx^T Ã δx + b̃^T δx + const
///     (3.198)-(3.202; note 3.200's sign: with b̃ the gradient, r_0 = +D^-½ V^T b̃).
///  5. The prior r(x) = r_0 + J_p (x ⊟ x̂) over the kept blocks at their linearization points x̂
///     (3.202, 3.209), evaluated by MarginalizationFactor.
/// All matrices are dense; the systems involved are a few hundred tangent dimensions at most.

#include <array>
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <ceres/cost_function.h>
#include <ceres/loss_function.h>

#include "msvio/backend/marginalization_options.h"
#include "msvio/core/params.h"
#include "msvio/core/status.h"

namespace msvio {

/// How a parameter block is perturbed (manifold.h).
enum class BlockManifold { kEuclidean, kQuaternion, kPose };

/// One parameter block of a linear system.
struct ParameterBlockInfo {
  const double* address = nullptr;  ///< identity of the block (its Ceres parameter block)
  int ambient_size = 0;
  int tangent_size = 0;
  BlockManifold manifold = BlockManifold::kEuclidean;
};

/// Block info for a manifold: sizes follow from the kind (Euclidean needs its size).
ParameterBlockInfo makeBlockInfo(const double* address, BlockManifold manifold, int euclidean_size = 0);

/// Dense normal equations of ½|r + J δx|²: H = J^T J, b = J^T r (the gradient at δx = 0).
struct LinearSystem {
  Eigen::MatrixXd H;
  Eigen::VectorXd b;
};

/// H = J^T J, b = J^T r (3.205)-(3.206).
LinearSystem linearSystemFromJacobian(const Eigen::MatrixXd& J, const Eigen::VectorXd& r);

/// Eigenvalue-thresholded pseudo-inverse of a small symmetric PSD block (a landmark's or another
/// mutually uncoupled block's information): eigenvalues <= eps count as zero, as in
/// schurComplement and (3.207), so an unconstrained direction contributes nothing. Fixed-size
/// (e.g. Matrix3d) or small dynamic matrices; allocation-free for fixed or max-size types.
template <class Mat>
Mat thresholdedPseudoInverse(const Mat& H, double eps) {
  const Eigen::SelfAdjointEigenSolver<Mat> es(H);
  auto inv = es.eigenvalues().eval();
  for (Eigen::Index e = 0; e < inv.size(); ++e) inv[e] = inv[e] > eps ? 1.0 / inv[e] : 0.0;
  return es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose();
}

/// Marginalizes the first m coordinates (3.188)-(3.189). H_mm is inverted by eigendecomposition,
/// eigenvalues <= eps (relative to nothing: absolute, like 3.207) treated as zero.
LinearSystem schurComplement(const LinearSystem& sys, int m, double eps);

/// Square-root form of a linear system: ½|r0 + J δx|² equals ½ δx^T H δx + b^T δx up to a constant
/// on the range of H (3.191-3.208). J has one row per kept eigenvalue.
struct LinearPrior {
  Eigen::MatrixXd J;
  Eigen::VectorXd r0;
  int rank = 0;
  double min_kept_eigenvalue = 0.0;  ///< smallest kept eigenvalue; only a lower bound (= ε) when
                                     ///< the full-rank Cholesky path was taken
};

/// Full rank (all eigenvalues > ε): Cholesky square root; otherwise the eigendecomposition.
LinearPrior priorFromLinearSystem(const LinearSystem& sys, double eps);

/// The marginalization prior r(x) = r0 + J (x ⊟ x̂) over the kept blocks (3.202).
struct MarginalizationPrior {
  std::vector<ParameterBlockInfo> blocks;   ///< kept blocks, in the column order of J
  std::vector<Eigen::VectorXd> x0;          ///< linearization points x̂ (ambient), one per block
  Eigen::MatrixXd J;                        ///< rank × Σ tangent sizes
  Eigen::VectorXd r0;                       ///< rank
  /// J^T J (Σ tangent sizes, square), cached for solvers that form normal equations
  /// (WindowSolver); empty when not computed (then a user forms it from J).
  Eigen::MatrixXd JtJ;
  int tangentDim() const { return static_cast<int>(J.cols()); }
};

/// x ⊟ x0 in the block's tangent space (3.209, exact Log), and optionally D = ∂(x ⊞ δ ⊟ x0)/∂δ at δ = 0.
void blockMinus(const ParameterBlockInfo& info, const double* x, const double* x0, double* dx,
                Eigen::MatrixXd* D);

/// Evaluates a MarginalizationPrior. Parameter blocks: prior.blocks in order (ambient sizes).
class MarginalizationFactor : public ceres::CostFunction {
 public:
  explicit MarginalizationFactor(std::shared_ptr<const MarginalizationPrior> prior);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  const MarginalizationPrior& prior() const { return *prior_; }

 private:
  std::shared_ptr<const MarginalizationPrior> prior_;
};

/// Collects the factors that touch the blocks to be marginalized and builds the prior (3.6.4).
class MarginalizationBuilder {
 public:
  /// Declares a parameter block (needed once for every block a residual uses). Its current value
  /// is copied as the linearization point x̂; keep the blocks unchanged until marginalize().
  void addParameterBlock(const ParameterBlockInfo& info);

  /// Adds a residual block evaluated at the blocks' current values. `loss` may be null; a robust
  /// loss is applied by scaling r and J by sqrt(ρ′(|r|²)), which keeps the gradient ρ′ J^T r exact.
  /// The cost function is evaluated immediately and not kept.
  Status addResidualBlock(const ceres::CostFunction* cost, const ceres::LossFunction* loss,
                          const std::vector<const double*>& blocks);

  /// Like addResidualBlock, for a residual on kept blocks only that the prior takes over unchanged
  /// (e.g. the first window's calibration prior): exempt from the rule that every residual
  /// touches a marginalized block.
  Status addCarriedResidualBlock(const ceres::CostFunction* cost, const ceres::LossFunction* loss,
                                 const std::vector<const double*>& blocks);

  /// Adds a marginalization prior (3.202) over its blocks (all declared before), evaluated at
  /// their current values. Same result as addResidualBlock(MarginalizationFactor(prior), ...) but
  /// enters as the quadratic form Dᵀ(J_pᵀJ_p)D, Dᵀ J_pᵀ r (D: ⊟ Jacobian, 3.209) — O(n²) with the
  /// prior's cached JtJ instead of a rank × n² product.
  Status addPrior(const MarginalizationPrior& prior);

  /// Marginalizes `marginalized`; every residual added must touch at least one of them (3.182).
  Result<MarginalizationPrior> marginalize(const std::vector<const double*>& marginalized,
                                           const MarginalizationOptions& options) const;

 private:
  // One residual block: its blocks, and in one buffer r (rows) followed by the tangent Jacobians
  // (rows × tangent size, column-major, one after the other). One small allocation per residual:
  // small blocks come from the heap arena, while one large growing buffer would be fresh mmap'd
  // pages each time (first-touch page faults cost more than the arithmetic here).
  struct Residual {
    int rows = 0;
    int num_blocks = 0;
    bool carried = false;  // on kept blocks only (addCarriedResidualBlock)
    std::array<int, 16> ids{};
    std::vector<double> data;
  };
  // A quadratic term ½δᵀHδ + bᵀδ over some blocks (a prior), in block order.
  struct DenseTerm {
    std::vector<int> block_ids;
    Eigen::MatrixXd H;
    Eigen::VectorXd b;
  };
  int findBlock(const double* address) const;
  /// Stage 1 of marginalize(): eliminates block i (tangent size T, neighbours of size ≤ 9), which
  /// shares no residual with any other block eliminated this way, on its neighbours' rows only.
  template <int T>
  void eliminateUncoupledBlock(LinearSystem& sys, int i, const std::vector<int>& neighbours,
                               const std::vector<int>& offset, double eps) const;
  /// H and b of every residual and dense term over the columns at `offset` (n coordinates).
  LinearSystem assembleSystem(const std::vector<int>& offset, int n) const;
  /// Stage 1 of marginalize() over the marginalized blocks order[0, num_marg_blocks): those that
  /// share no residual with each other, smallest first; returns which blocks it eliminated.
  std::vector<int> eliminateUncoupledBlocks(LinearSystem& sys, const std::vector<int>& order, size_t num_marg_blocks,
                                            const std::vector<int>& offset, double eps) const;
  std::vector<ParameterBlockInfo> blocks_;
  std::vector<Eigen::VectorXd> values_;  // values at addResidualBlock time (linearization points)
  std::vector<Residual> residuals_;
  std::vector<double> scratch_;  // ambient Jacobians of the residual being added
  std::vector<DenseTerm> dense_;
};

}  // namespace msvio
