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

/// A parameter block of the window's state as the solver sees it: a keyframe's pose [p, q] (7 → 6)
/// or speed/bias [v, b_a, b_ω] (9), or a global block — a parameter shared by residuals of many
/// keyframes (a camera extrinsic, a time offset, IMU intrinsics; addGlobalBlock).
struct SolverBlock {
  enum class Kind { kPose, kSpeedBias, kGlobal };
  Kind kind = Kind::kPose;
  int index = 0;  ///< the keyframe, or the global block
  static SolverBlock pose(int keyframe) { return {Kind::kPose, keyframe}; }
  static SolverBlock speedBias(int keyframe) { return {Kind::kSpeedBias, keyframe}; }
  static SolverBlock global(int g) { return {Kind::kGlobal, g}; }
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
  /// Adds a global block after reset() and before any residual, and returns its index: a pose
  /// [p, q] (kPose, 7 values, 6 tangent) or a vector of at most kMaxGlobalSize values
  /// (kEuclidean); a landmark residual may use only global blocks of at most kMaxGlobalTangent
  /// tangent dimensions (state residuals and priors any). Global blocks come first in the reduced
  /// state (the newest keyframe stays last, latestCovariance), in the order added.
  Result<int> addGlobalBlock(const double* value, BlockManifold manifold, int euclidean_size = 0);
  /// Global block g's value (ambient); the solution after solve().
  const double* global(int g) const { return gx_.data() + globals_[static_cast<size_t>(g)].x_offset; }
  int numGlobalBlocks() const { return static_cast<int>(globals_.size()); }
  /// Tangent dimension of the reduced state: the global blocks, then 15 per keyframe.
  int reducedDim() const { return global_dim_ + 15 * num_kf_; }
  static constexpr int kMaxGlobalTangent = 6;  ///< of a global block that landmark residuals use
  static constexpr int kMaxGlobalSize = 15;    ///< of a Euclidean global block (the IMU intrinsics)
  static constexpr int kMaxGlobalsPerLandmarkResidual = 2;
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
  /// `observer`, landmark, then the global blocks `globals`, at most
  /// kMaxGlobalsPerLandmarkResidual), e.g. ReprojectionFactor, AnchoredReprojectionFactor or
  /// CalibratedReprojectionFactor. `cost` and `loss` (may be null) must outlive the solve. The
  /// residuals of one landmark need not be consecutive.
  Status addLandmarkResidual(const ceres::CostFunction* cost, const ceres::LossFunction* loss, int anchor,
                             int observer, int landmark, const std::vector<int>& globals = {});
  /// A residual (2 rows) on the landmark block (and global blocks) alone, e.g.
  /// AnchorObservationFactor.
  Status addLandmarkOnlyResidual(const ceres::CostFunction* cost, const ceres::LossFunction* loss,
                                 int landmark, const std::vector<int>& globals = {});
  /// A residual on state blocks only (IMU factor, gauge and bias priors; at most 4 blocks).
  Status addStateResidual(const ceres::CostFunction* cost, const ceres::LossFunction* loss,
                          const std::vector<SolverBlock>& blocks);
  /// A marginalization prior; `blocks[i]` is the state block of prior->blocks[i] (a kPose block,
  /// or a kEuclidean block of the same size: 9 for a speed/bias). The prior must outlive the solve.
  Status addPrior(std::shared_ptr<const MarginalizationPrior> prior,
                  const std::vector<SolverBlock>& blocks);

  /// Minimizes the total cost from the current values. Fails only if the cost cannot be evaluated
  /// at the initial values; a step whose evaluation fails is rejected.
  Result<WindowSolverSummary> solve(const WindowSolverOptions& options);

  /// Information of the state at the final estimate with every landmark eliminated (3.188),
  /// reducedDim() square: the global blocks' tangents in the order added, then [δp δθ δv δb_a δb_ω]
  /// per keyframe — the undamped reduced system of the last linearization (4.1). A landmark's information is pseudo-inverted: eigenvalues at or
  /// below `landmark_information_threshold` count as zero (as schurComplement does), so an
  /// unconstrained landmark direction adds nothing. Valid after a successful solve().
  const Eigen::MatrixXd& reducedInformation(double landmark_information_threshold);

  /// Covariance of the newest keyframe's 15 states, ((JᵀJ)⁻¹) restricted to them (so with the
  /// global blocks' uncertainty marginalized, not conditioned on), from
  /// reducedInformation(): Jacobi-scaled Cholesky of the reduced system with the newest
  /// keyframe last, and only its 15×15 triangle inverted (as covariance.h's blockCovariance).
  /// Fails when the reduced system is not positive definite.
  /// global_cov (optional): also the global blocks' covariance (their tangents in the order
  /// added, marginal over every keyframe state and landmark), from the same factorization by
  /// solving for the first columns of the inverse — O(n² g) for g global coordinates; left empty
  /// without global blocks.
  Status latestCovariance(double landmark_information_threshold, Eigen::Matrix<double, 15, 15>& cov,
                          Eigen::MatrixXd* global_cov = nullptr);

  /// Total cost ½Σρ(|r|²) at the current values (evaluates every residual).
  Result<double> cost();

 private:
  static constexpr int kStride = 16;  // doubles per keyframe in x_: pose (7) + speed/bias (9)
  static constexpr int kMaxStateBlocks = 5;  // IMU factor with the accelerometer scale

  struct LandmarkResidual {
    const ceres::CostFunction* cost;
    const ceres::LossFunction* loss;
    int anchor, observer, landmark;  // anchor = observer = −1: on the landmark alone
    int num_globals = 0;
    int globals[kMaxGlobalsPerLandmarkResidual] = {-1, -1};
    int global_jacobians = -1;  // with globals: index of its first Jacobian in Evaluation::lm_global
  };
  struct StateResidual {
    const ceres::CostFunction* cost;
    const ceres::LossFunction* loss;
    int num_blocks;
    SolverBlock blocks[kMaxStateBlocks];
    int rows, cols;  // residuals, tangent columns
    size_t offset;   // into Evaluation::state: r (rows), then J (rows × cols, column-major)
  };
  struct GlobalBlock {
    BlockManifold manifold;
    int ambient, tangent;
    int x_offset;        // into gx_
    int reduced_offset;  // its first column in the reduced state
  };
  struct PriorTerm {
    std::shared_ptr<const MarginalizationPrior> prior;
    std::vector<SolverBlock> blocks;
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
    std::vector<Eigen::Matrix<double, 2, kMaxGlobalTangent>> lm_global;  // tangent, loss-corrected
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

  bool evaluate(const double* x, const double* l, const double* g, bool jacobians, Evaluation& e);
  // Sizes, offsets and values of state blocks (keyframe or global).
  int tangentSize(const SolverBlock& b) const;
  int ambientSize(const SolverBlock& b) const;
  int reducedOffset(const SolverBlock& b) const;
  bool onPoseManifold(const SolverBlock& b) const;
  bool validBlock(const SolverBlock& b) const;
  /// Global block g exists and is small enough for a landmark residual (kMaxGlobalTangent).
  bool landmarkGlobalOk(int g) const;
  size_t poseBlockCount(const std::vector<SolverBlock>& blocks) const;
  const double* value(const double* x, const double* g, const SolverBlock& b) const;
  const Eigen::Matrix<double, 4, 3>& quaternionJacobian(const SolverBlock& b) const;
  /// Hpp_, gp_ and u_ terms of a landmark residual's global blocks (their pairs with each other
  /// and with the residual's poses), D: landmark dimension.
  template <int D>
  void linearizeGlobalTerms(int residual);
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
  std::vector<GlobalBlock> globals_;
  int global_dim_ = 0;  // Σ tangent sizes of the global blocks
  std::vector<double> gx_, gx_new_;
  std::vector<Eigen::Matrix<double, 4, 3>> global_plus_jac_;  // per global block (pose manifold only)
  std::vector<double> x_, x_new_;
  std::vector<double> landmarks_, landmarks_new_;
  std::vector<LandmarkResidual> lm_res_;
  std::vector<StateResidual> state_res_;
  std::vector<PriorTerm> priors_;
  // Per landmark: its residuals (indices into lm_res_) and the keyframes they touch.
  std::vector<int> res_begin_, res_index_;
  // Touches: the distinct state blocks a landmark's residuals use (poses, globals), as their
  // reduced-state column offset and dimension (6 for a pose, ≤ kMaxGlobalTangent for a global).
  std::vector<int> touch_begin_, touch_offset_, touch_dim_;
  // Per landmark residual, kTouchSlots entries: touch index of its anchor, observer, globals.
  static constexpr int kTouchSlots = 2 + kMaxGlobalsPerLandmarkResidual;
  std::vector<int> res_touch_;
  std::vector<int> scratch_int_;
  Evaluation cur_, cand_;
  // Linear system at cur_ (undamped): pose part of JᵀJ (lower triangle), gradient, and per
  // landmark H_ll = (JᵀJ)_ll (d×d, top-left of a 3×3), g_l, and u_k = (JᵀJ)_{pose k, l}
  // (6×d) for each touched keyframe k.
  Eigen::MatrixXd Hpp_;
  Eigen::VectorXd gp_, gl_;
  std::vector<Eigen::Matrix3d> Hll_, Wll_;      // per landmark; W: inverse of the damped H_ll
  std::vector<Eigen::Matrix<double, 6, 3>> u_;  // parallel to touch_offset_: top touch_dim_ rows used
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
