#pragma once
/// @file Native trust-region solver for the sliding-window problem (docs/backend.md, "Solver").
///
/// The window's least-squares problem has a fixed structure that a general sparse solver cannot
/// exploit fully: a few keyframes with 15 tangent dimensions each ([δp δθ | δv δb_a δb_ω], pose
/// tangent first), and many small landmark blocks — 1-D inverse depths (3.166) or 3-D anchored
/// bearings [x, y, ρ] (factors/anchored_reprojection_factor.h) — each touching only the poses that
/// observe it (3.165-3.173). This solver works on exactly that structure:
///  - residual blocks are the same ceres::CostFunction objects the Ceres path uses (called through
///    CostFunction::Evaluate); ambient pose Jacobians are mapped to the tangent space with the
///    PoseManifold's PlusJacobian (manifold.h);
///  - robust losses follow ceres::Corrector (Triggs et al.): r and J scaled by √ρ′ and, where
///    ρ″ > 0, the second-order correction of J; the cost is ½ρ(|r|²);
///  - the marginalization prior (3.202) is evaluated densely, and its information J_pᵀJ_p
///    (MarginalizationPrior::JtJ) enters the normal equations as Dᵀ(J_pᵀJ_p)D (D = J_r⁻¹ blocks of
///    ⊟, 3.209) — never as a rank × n Jacobian product per iteration;
///  - every landmark is eliminated in closed form (3.188 with a d×d block, d = 1 or 3): its Schur
///    complement u W uᵀ (u: the observing poses' 6×d coupling, W: the inverse of its d×d damped
///    information) is a rank-d update of those poses' 6×6 blocks of the dense 15N×15N reduced
///    system, which is factored by a dense Cholesky (LLT); the landmarks follow by
///    back-substitution;
///  - Levenberg–Marquardt or Powell's dogleg (C.2) on the Jacobi-scaled problem with the
///    trust-region rules of Ceres' TrustRegionMinimizer (step quality = actual / model cost
///    decrease, accepted above 1e-3), and Ceres' function / gradient / parameter tolerances.
/// All buffers are kept between solves; a solve of the same problem size allocates nothing (the
/// cost functions' own Evaluate aside). Loops run in insertion order: results are bit-for-bit
/// reproducible and independent of heap layout.

#include <ceres/cost_function.h>
#include <ceres/loss_function.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "msvio/backend/manifold.h"
#include "msvio/backend/window_solver_options.h"
#include "msvio/backend/marginalization.h"
#include "msvio/core/status.h"

namespace msvio {

/// Outcome of one solve.
struct WindowSolverSummary {
  int iterations = 0;  ///< step attempts
  int successful_steps = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  bool converged = false;  ///< a tolerance was reached (else: iteration limit)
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

  /// Starts a new problem with `num_keyframes` keyframes and landmarks of `landmark_dim`
  /// coordinates (1: inverse depth, 3: anchored bearing); residuals and landmarks are cleared,
  /// buffers kept.
  void reset(int num_keyframes, int landmark_dim = 1);
  /// Keyframe k's pose [p (3), q (4: x y z w)] and speed/bias [v, b_a, b_ω]: set before solve(),
  /// read the solution after.
  double* pose(int k) { return x_.data() + kStride * k; }
  double* speedBias(int k) { return x_.data() + kStride * k + 7; }
  const double* pose(int k) const { return x_.data() + kStride * k; }
  const double* speedBias(int k) const { return x_.data() + kStride * k + 7; }
  /// Adds a landmark (landmarkDim() values, copied) and returns its index.
  int addLandmark(const double* value);
  /// Landmark i's current value (landmarkDim() values); the solution after solve().
  const double* landmark(int i) const { return landmarks_.data() + static_cast<ptrdiff_t>(dim_) * i; }
  int numLandmarks() const { return static_cast<int>(landmarks_.size()) / dim_; }
  int landmarkDim() const { return dim_; }
  int numKeyframes() const { return num_kf_; }

  /// A residual (2 rows) of landmark `landmark` with parameter blocks (pose of `anchor`, pose of
  /// `observer`, landmark), e.g. ReprojectionFactor or AnchoredReprojectionFactor. `cost` and
  /// `loss` (may be null) must outlive the solve. The residuals of one landmark need not be
  /// consecutive.
  Status addLandmarkResidual(const ceres::CostFunction* cost, const ceres::LossFunction* loss, int anchor,
                             int observer, int landmark);
  /// A residual (2 rows) on the landmark block alone, e.g. AnchorObservationFactor.
  Status addLandmarkOnlyResidual(const ceres::CostFunction* cost, const ceres::LossFunction* loss,
                                 int landmark);
  /// A residual on keyframe blocks only (IMU factor, gauge and bias priors; at most 4 blocks).
  Status addStateResidual(const ceres::CostFunction* cost, const ceres::LossFunction* loss,
                          const std::vector<KeyframeBlock>& blocks);
  /// A marginalization prior; `blocks[i]` is the keyframe block of prior->blocks[i] (a kPose or a
  /// 9-D kEuclidean block). The prior must outlive the solve.
  Status addPrior(std::shared_ptr<const MarginalizationPrior> prior,
                  const std::vector<KeyframeBlock>& blocks);

  /// Minimizes the total cost from the current values. Fails only if the cost cannot be evaluated
  /// at the initial values; a step whose evaluation fails is rejected.
  Result<WindowSolverSummary> solve(const WindowSolverOptions& options);

  /// Information of the keyframe states at the final estimate with every landmark eliminated
  /// (3.188), 15N × 15N in [δp δθ δv δb_a δb_ω] per keyframe — the undamped reduced system of the
  /// last linearization (4.1). A landmark's information is pseudo-inverted: eigenvalues at or
  /// below `landmark_information_threshold` count as zero (as schurComplement does), so an
  /// unconstrained landmark direction adds nothing. Valid after a successful solve().
  const Eigen::MatrixXd& reducedInformation(double landmark_information_threshold);

  /// Covariance of the newest keyframe's 15 states, ((JᵀJ)⁻¹) restricted to them, from
  /// reducedInformation(): Jacobi-scaled Cholesky of the reduced system with the newest
  /// keyframe last, and only its 15×15 triangle inverted (as covariance.h's blockCovariance).
  /// Fails when the reduced system is not positive definite.
  Status latestCovariance(double landmark_information_threshold, Eigen::Matrix<double, 15, 15>& cov);

  /// Total cost ½Σρ(|r|²) at the current values (evaluates every residual).
  Result<double> cost();

 private:
  static constexpr int kStride = 16;  // doubles per keyframe in x_: pose (7) + speed/bias (9)
  static constexpr int kMaxStateBlocks = 4;

  struct LandmarkResidual {
    const ceres::CostFunction* cost;
    const ceres::LossFunction* loss;
    int anchor, observer, landmark;  // anchor = observer = −1: on the landmark alone
  };
  struct StateResidual {
    const ceres::CostFunction* cost;
    const ceres::LossFunction* loss;
    int num_blocks;
    KeyframeBlock blocks[kMaxStateBlocks];
    int rows, cols;  // residuals, tangent columns
    size_t offset;   // into Evaluation::state: r (rows), then J (rows × cols, column-major)
  };
  struct PriorTerm {
    std::shared_ptr<const MarginalizationPrior> prior;
    std::vector<KeyframeBlock> blocks;
    std::vector<int> col;      // tangent column of block i in the prior
    std::vector<int> reduced;  // its offset in the 15N reduced state
    Eigen::MatrixXd JtJ;       // only when the prior carries none
    Eigen::VectorXd Jtr0;
    size_t r_offset, dx_offset, rot_offset;
    const Eigen::MatrixXd& information() const { return prior->JtJ.size() > 0 ? prior->JtJ : JtJ; }
  };
  struct LandmarkEval {
    Eigen::Matrix<double, 2, 6> Ja, Jo;  // tangent, loss-corrected
    Eigen::Matrix<double, 2, 3> Jl;      // the first dim_ columns are used
    Eigen::Vector2d r;
  };
  struct Evaluation {
    std::vector<LandmarkEval> lm;
    std::vector<double> state;
    std::vector<double> prior_r, prior_dx;
    std::vector<Eigen::Matrix3d> prior_D;  // J_r⁻¹ of each pose block of each prior
    double cost = 0.0;
  };

  /// Trust-region state of one solve (window_solver_trust_region.cpp).
  struct TrustRegionState {
    double radius = 0.0;
    double decrease_factor = 2.0;  // LM
    double mu = 0.0;               // dogleg: regularization of the Gauss–Newton solve
    bool reuse = false;            // dogleg: the Gauss–Newton and Cauchy points are still valid
    double alpha = 0.0;            // dogleg: Cauchy step length along −g_z
    double gz_norm = 0.0;          // dogleg: |g_z|
  };
  enum class StepOutcome { kInvalid, kAccepted, kRejected };
  /// Dogleg step (C.2) into dp_, dl_; false if the Gauss–Newton point cannot be computed.
  /// step_norm_z: the step length in the scaled space.
  bool doglegStep(const WindowSolverOptions& options, TrustRegionState& tr, double& step_norm_z);
  /// Levenberg–Marquardt step into dp_, dl_; false if the damped system cannot be solved.
  bool levenbergMarquardtStep(const WindowSolverOptions& options, const TrustRegionState& tr);
  /// Ceres' radius (and dogleg μ) update after an invalid, accepted or rejected step.
  void updateTrustRegion(const WindowSolverOptions& options, TrustRegionState& tr, StepOutcome outcome,
                         double quality, double step_norm_z);
  /// diag_p_, diag_l_: the clamped Jacobi-scaled diagonal of the damping, unscaled.
  void dampingDiagonal(const WindowSolverOptions& options);
  double landmarkDiagonal(int j) const;  ///< entry j of the landmark part of diag(JᵀJ)
  double gradientMaxNorm() const;
  double stateNorm() const;  ///< |x| over every parameter (ambient)

  bool evaluate(const double* x, const double* l, bool jacobians, Evaluation& e);
  void linearize();
  template <int D>
  void linearizeLandmarks();
  /// W_i = (H_ll,i + Λ_i)⁻¹ for every landmark (lambda_l = null: the undamped pseudo-inverse with
  /// eigenvalues <= threshold dropped). False if a damped block is not positive definite.
  template <int D>
  bool invertLandmarkBlocks(const Eigen::VectorXd* lambda_l, double threshold);
  /// S_ −= Σ_i u_i W_i u_iᵀ (lower triangle) and, with_rhs, rhs_ += Σ_i u_i W_i g_i.
  template <int D>
  void eliminateLandmarks(bool with_rhs);
  template <int D>
  void backSubstitute(const Eigen::VectorXd& dp, Eigen::VectorXd& dl) const;
  template <int D>
  void landmarkProducts(const Eigen::VectorXd& vp, const Eigen::VectorXd& vl, double& sq,
                        double& dot_r) const;
  bool solveReduced(const Eigen::VectorXd& lambda_p, const Eigen::VectorXd& lambda_l, Eigen::VectorXd& dp,
                    Eigen::VectorXd& dl);
  /// Σ|J v|² and Σ rᵀJv over all residuals at the current linearization.
  void jacobianProducts(const Eigen::VectorXd& vp, const Eigen::VectorXd& vl, double& sq, double& dot_r);
  void plus(const Eigen::VectorXd& dp, const Eigen::VectorXd& dl);
  void prepare();

  int num_kf_ = 0;
  int dim_ = 1;  // landmark dimension
  std::vector<double> x_, x_new_;
  std::vector<double> landmarks_, landmarks_new_;
  std::vector<LandmarkResidual> lm_res_;
  std::vector<StateResidual> state_res_;
  std::vector<PriorTerm> priors_;
  // Per landmark: its residuals (indices into lm_res_) and the keyframes they touch.
  std::vector<int> res_begin_, res_index_;
  std::vector<int> touch_begin_, touch_kf_;
  std::vector<int> res_touch_;  // per landmark residual: touch index of its anchor, then of its observer
  std::vector<int> scratch_int_;
  Evaluation cur_, cand_;
  // Linear system at cur_ (undamped): pose part of JᵀJ (lower triangle), gradient, and per
  // landmark H_ll = (JᵀJ)_ll (d×d, top-left of a 3×3), g_l, and u_k = (JᵀJ)_{pose k, l}
  // (6×d) for each touched keyframe k.
  Eigen::MatrixXd Hpp_;
  Eigen::VectorXd gp_, gl_;
  std::vector<Eigen::Matrix3d> Hll_, Wll_;      // per landmark; W: inverse of the damped H_ll
  std::vector<Eigen::Matrix<double, 6, 3>> u_;  // parallel to touch_kf_
  Eigen::MatrixXd S_, C_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  Eigen::VectorXd rhs_;
  std::vector<Eigen::Matrix<double, 4, 3>> plus_jac_;  // per keyframe, at the point being evaluated
  std::vector<double> amb_scratch_;                    // ambient Jacobians of one state residual
  std::vector<double> prior_M_, prior_v_, prior_w_;    // prior scratch (n_p², n_p, max(n_p, rank))
  // Solve state: Jacobi scaling, damping diagonal, dogleg vectors, step.
  Eigen::VectorXd scale_p_, scale_l_, diag_p_, diag_l_, e_p_, e_l_, gz_p_, gz_l_, lambda_p_, lambda_l_;
  Eigen::VectorXd gn_p_, gn_l_, dp_, dl_;
  PoseManifold pose_manifold_;
  bool linearized_ = false;
};

}  // namespace msvio
