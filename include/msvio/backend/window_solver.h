#pragma once
/// @file Native trust-region solver for the sliding-window problem (docs/backend.md, "Solver").
///
/// The window's least-squares problem has a fixed structure that a general sparse solver cannot
/// exploit fully: a few keyframes with 15 tangent dimensions each ([δp δθ | δv δb_a δb_ω], pose
/// tangent first), and many 1-D inverse depths, each touching only the poses that observe it
/// (3.165-3.173). This solver works on exactly that structure:
///  - residual blocks are the same ceres::CostFunction objects the Ceres path uses (called through
///    CostFunction::Evaluate); ambient pose Jacobians are mapped to the tangent space with the
///    PoseManifold's PlusJacobian (manifold.h);
///  - robust losses follow ceres::Corrector (Triggs et al.): r and J scaled by √ρ′ and, where
///    ρ″ > 0, the second-order correction of J; the cost is ½ρ(|r|²);
///  - the marginalization prior (3.202) is evaluated densely, and its information J_pᵀJ_p
///    (MarginalizationPrior::JtJ) enters the normal equations as Dᵀ(J_pᵀJ_p)D (D = J_r⁻¹ blocks of
///    ⊟, 3.209) — never as a rank × n Jacobian product per iteration;
///  - every inverse depth is eliminated in closed form (3.188 with a 1-D block): its Schur
///    complement is a rank-1 update of the observing poses' 6×6 blocks of the dense 15N×15N
///    reduced system, which is factored by a dense Cholesky (LLT); the depths follow by
///    back-substitution;
///  - Levenberg–Marquardt or Powell's dogleg (C.2) on the Jacobi-scaled problem with the
///    trust-region rules of Ceres' TrustRegionMinimizer (step quality = actual / model cost
///    decrease, accepted above 1e-3), and Ceres' function / gradient / parameter tolerances.
/// All buffers are kept between solves; a solve of the same problem size allocates nothing (the
/// cost functions' own Evaluate aside). Loops run in insertion order: results are bit-for-bit
/// reproducible and independent of heap layout.

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <ceres/cost_function.h>
#include <ceres/loss_function.h>

#include "msvio/backend/manifold.h"
#include "msvio/backend/marginalization.h"
#include "msvio/core/status.h"

namespace msvio {

/// Parameters of WindowSolver (defaults = Ceres' Solver::Options defaults).
struct WindowSolverOptions {
  bool dogleg = true;                  ///< dogleg (true) or Levenberg–Marquardt
  int max_iterations = 8;              ///< step attempts (accepted or not), as Ceres counts them [-]
  double function_tolerance = 1e-6;    ///< stop when |Δcost| <= this · cost [-]
  double gradient_tolerance = 1e-10;   ///< stop when max |gradient| <= this [-]
  double parameter_tolerance = 1e-8;   ///< stop when |δ| <= this · (|x| + this) [-]
  double initial_radius = 1e4;         ///< initial trust-region radius [-]
  double max_radius = 1e16;            ///< [-]
  double min_relative_decrease = 1e-3; ///< steps with a smaller actual/model ratio are rejected [-]
  double min_diagonal = 1e-6;          ///< clamp of the scaled diagonal in the damping [-]
  double max_diagonal = 1e32;          ///< [-]
  /// Inverse depths whose information (JᵀJ)_dd is at or below this are left out of
  /// reducedInformation() (zero pseudo-inverse, as schurComplement does) [-].
  double depth_information_threshold = 1e-8;
  /// Wall-clock limit [s], 0 = none (a limit makes results depend on machine load).
  double max_time_s = 0.0;
};

/// Outcome of one solve.
struct WindowSolverSummary {
  int iterations = 0;        ///< step attempts
  int successful_steps = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  bool converged = false;    ///< a tolerance was reached (else: iteration limit)
};

/// Identifies a keyframe block: its pose [p, q] (7 → 6) or its speed/bias [v, b_a, b_ω] (9).
struct KeyframeBlock {
  int keyframe = 0;
  bool pose = true;
};

class WindowSolver {
 public:
  WindowSolver();
  ~WindowSolver();
  WindowSolver(const WindowSolver&) = delete;
  WindowSolver& operator=(const WindowSolver&) = delete;

  /// Starts a new problem with `num_keyframes` keyframes (residuals and depths cleared; buffers kept).
  void reset(int num_keyframes);
  /// Keyframe k's pose [p (3), q (4: x y z w)] and speed/bias [v, b_a, b_ω]: set before solve(),
  /// read the solution after.
  double* pose(int k) { return x_.data() + kStride * k; }
  double* speedBias(int k) { return x_.data() + kStride * k + 7; }
  const double* pose(int k) const { return x_.data() + kStride * k; }
  const double* speedBias(int k) const { return x_.data() + kStride * k + 7; }
  /// Adds an inverse depth [1/m] and returns its index.
  int addDepth(double value);
  double depth(int i) const { return depths_[static_cast<size_t>(i)]; }
  int numDepths() const { return static_cast<int>(depths_.size()); }
  int numKeyframes() const { return num_kf_; }

  /// A residual of depth `depth` with parameter blocks (pose of `anchor`, pose of `observer`,
  /// depth), e.g. ReprojectionFactor. `cost` and `loss` (may be null) must outlive the solve.
  /// The residuals of one depth need not be consecutive.
  Status addDepthResidual(const ceres::CostFunction* cost, const ceres::LossFunction* loss, int anchor, int observer,
                          int depth);
  /// A residual on keyframe blocks only (IMU factor, gauge and bias priors; at most 4 blocks).
  Status addStateResidual(const ceres::CostFunction* cost, const ceres::LossFunction* loss,
                          const std::vector<KeyframeBlock>& blocks);
  /// A marginalization prior; `blocks[i]` is the keyframe block of prior->blocks[i] (a kPose or a
  /// 9-D kEuclidean block). The prior must outlive the solve.
  Status addPrior(std::shared_ptr<const MarginalizationPrior> prior, const std::vector<KeyframeBlock>& blocks);

  /// Minimizes the total cost from the current values. Fails only if the cost cannot be evaluated
  /// at the initial values; a step whose evaluation fails is rejected.
  Result<WindowSolverSummary> solve(const WindowSolverOptions& options);

  /// Information of the keyframe states at the final estimate with every inverse depth eliminated
  /// (3.188), 15N × 15N in [δp δθ δv δb_a δb_ω] per keyframe — the undamped reduced system of the
  /// last linearization (4.1). Valid after a successful solve().
  const Eigen::MatrixXd& reducedInformation(double depth_information_threshold);

  /// Covariance of the newest keyframe's 15 states, ((JᵀJ)⁻¹) restricted to them, from
  /// reducedInformation(): Jacobi-scaled Cholesky of the reduced system with the newest
  /// keyframe last, and only its 15×15 triangle inverted (as covariance.h's blockCovariance).
  /// Fails when the reduced system is not positive definite.
  Status latestCovariance(double depth_information_threshold, Eigen::Matrix<double, 15, 15>& cov);

  /// Total cost ½Σρ(|r|²) at the current values (evaluates every residual).
  Result<double> cost();

 private:
  static constexpr int kStride = 16;  // doubles per keyframe in x_: pose (7) + speed/bias (9)
  static constexpr int kMaxStateBlocks = 4;

  struct DepthResidual {
    const ceres::CostFunction* cost;
    const ceres::LossFunction* loss;
    int anchor, observer, depth;
  };
  struct StateResidual {
    const ceres::CostFunction* cost;
    const ceres::LossFunction* loss;
    int num_blocks;
    KeyframeBlock blocks[kMaxStateBlocks];
    int rows, cols;   // residuals, tangent columns
    size_t offset;    // into Evaluation::state: r (rows), then J (rows × cols, column-major)
  };
  struct PriorTerm {
    std::shared_ptr<const MarginalizationPrior> prior;
    std::vector<KeyframeBlock> blocks;
    std::vector<int> col;        // tangent column of block i in the prior
    std::vector<int> reduced;    // its offset in the 15N reduced state
    Eigen::MatrixXd JtJ;         // only when the prior carries none
    Eigen::VectorXd Jtr0;
    size_t r_offset, dx_offset, rot_offset;
    const Eigen::MatrixXd& information() const { return prior->JtJ.size() > 0 ? prior->JtJ : JtJ; }
  };
  struct DepthEval {
    Eigen::Matrix<double, 2, 6> Ja, Jo;  // tangent, loss-corrected
    Eigen::Vector2d jd, r;
  };
  struct Evaluation {
    std::vector<DepthEval> depth;
    std::vector<double> state;
    std::vector<double> prior_r, prior_dx;
    std::vector<Eigen::Matrix3d> prior_D;  // J_r⁻¹ of each pose block of each prior
    double cost = 0.0;
  };

  bool evaluate(const double* x, const double* d, bool jacobians, Evaluation& e);
  void linearize();
  bool solveReduced(const Eigen::VectorXd& lambda_p, const Eigen::VectorXd& lambda_d, Eigen::VectorXd& dp,
                    Eigen::VectorXd& dd);
  /// Σ|J v|² and Σ rᵀJv over all residuals at the current linearization.
  void jacobianProducts(const Eigen::VectorXd& vp, const Eigen::VectorXd& vd, double& sq, double& dot_r);
  void plus(const Eigen::VectorXd& dp, const Eigen::VectorXd& dd);
  void prepare();

  int num_kf_ = 0;
  std::vector<double> x_, x_new_;
  std::vector<double> depths_, depths_new_;
  std::vector<DepthResidual> depth_res_;
  std::vector<StateResidual> state_res_;
  std::vector<PriorTerm> priors_;
  // Per depth: its residuals (indices into depth_res_) and the keyframes they touch.
  std::vector<int> res_begin_, res_index_;
  std::vector<int> touch_begin_, touch_kf_;
  std::vector<int> res_touch_;  // per depth residual: touch index of its anchor, then of its observer
  std::vector<int> scratch_int_;
  Evaluation cur_, cand_;
  // Linear system at cur_ (undamped): pose part of JᵀJ (lower triangle), gradient, and per depth
  // h = (JᵀJ)_dd, g_d, and u_k = (JᵀJ)_{pose k, d} for each touched keyframe k.
  Eigen::MatrixXd Hpp_;
  Eigen::VectorXd gp_, hd_, gd_;
  std::vector<Eigen::Matrix<double, 6, 1>> u_;  // parallel to touch_kf_
  Eigen::MatrixXd S_, C_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::VectorXd rhs_;
  std::vector<Eigen::Matrix<double, 4, 3>> plus_jac_;  // per keyframe, at the point being evaluated
  std::vector<double> amb_scratch_;              // ambient Jacobians of one state residual
  std::vector<double> prior_M_, prior_v_, prior_w_;  // prior scratch (n_p², n_p, max(n_p, rank))
  // Solve state: Jacobi scaling, damping diagonal, dogleg vectors, step.
  Eigen::VectorXd scale_p_, scale_d_, diag_p_, diag_d_, e_p_, e_d_, gz_p_, gz_d_, lambda_p_, lambda_d_;
  Eigen::VectorXd gn_p_, gn_d_, dp_, dd_;
  PoseManifold pose_manifold_;
  bool linearized_ = false;
};

}  // namespace msvio
