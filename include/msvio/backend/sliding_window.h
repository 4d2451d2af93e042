#pragma once
/// @file The tightly-coupled sliding-window estimator (thesis 3.5-3.6, 4.1-4.2).
///
/// State (3.165)-(3.166): per keyframe a pose block [p (3), q (4: x y z w)] (PoseManifold, right
/// perturbation) and a speed/bias block [v, b_a, b_ω] (9); per feature trail one landmark in the
/// camera of its first (anchor) keyframe: [x, y, ρ] with the anchor observation as a measurement
/// (default), or the thesis' single inverse depth (landmark_model). Cost (3.168)-(3.173):
///   marginalization prior + Σ IMU factors + Σ Cauchy(reprojection factors) [+ gauge prior, 4.2]
/// solved by a trust-region method (dogleg by default, C.2) with the landmarks eliminated first
/// (Schur complement, C.3): the native WindowSolver (window_solver.h, default), which exploits the
/// window's structure, or Ceres' DENSE_SCHUR solver (the reference); both minimize the same cost
/// with the same factors, for either landmark model.
/// After each optimization one keyframe leaves the window (two-way marginalization, 3.6.3):
///  - the oldest, when the two newest keyframes have enough parallax: its pose, speed/bias and the
///    inverse depths anchored in it are marginalized into the prior (3.6.4); trails that continue
///    are re-anchored in their next keyframe with the depth the estimate implies;
///  - otherwise the second newest: its visual observations are dropped, the IMU preintegrations on
///    either side are merged into one, and its blocks are marginalized out of the prior if there.
/// The gauge prior is used until the first marginalization, whose prior then carries the gauge.

#include <array>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "msvio/backend/factors/bias_prior.h"
#include "msvio/backend/factors/gauge_prior.h"
#include "msvio/backend/marginalization.h"
#include "msvio/backend/trail_selector.h"
#include "msvio/core/params.h"
#include "msvio/core/pose.h"
#include "msvio/core/status.h"
#include "msvio/core/time.h"
#include "msvio/imu/imu_options.h"
#include "msvio/imu/preintegrator.h"
#include "msvio/imu/propagator.h"
#include "msvio/sensors/calibration.h"

namespace msvio {

/// Which solver minimizes the window cost (SlidingWindowOptions::solver).
enum class WindowSolverType {
  kNative,  ///< WindowSolver (window_solver.h), structured for this problem
  kCeres,   ///< Ceres' DENSE_SCHUR trust-region solver (the reference)
};
constexpr std::array<EnumName<WindowSolverType>, 2> enumNames(WindowSolverType) {
  return {{{WindowSolverType::kNative, "native"}, {WindowSolverType::kCeres, "ceres"}}};
}

/// Trust-region strategy of either solver (C.2).
enum class TrustRegionStrategy {
  kDogleg,              ///< Powell's dogleg
  kLevenbergMarquardt,  ///< Levenberg–Marquardt
};
constexpr std::array<EnumName<TrustRegionStrategy>, 2> enumNames(TrustRegionStrategy) {
  return {{{TrustRegionStrategy::kDogleg, "dogleg"}, {TrustRegionStrategy::kLevenbergMarquardt, "lm"}}};
}

/// Parameterization of a trail's landmark in its anchor keyframe.
enum class LandmarkModel {
  /// [x, y, ρ] with the anchor observation as a residual (factors/anchored_reprojection_factor.h).
  kAnchoredBearing,
  /// The thesis' single inverse depth along the anchor observation, treated as exact (3.136).
  kInverseDepth,
};
constexpr std::array<EnumName<LandmarkModel>, 2> enumNames(LandmarkModel) {
  return {{{LandmarkModel::kAnchoredBearing, "anchored_bearing"}, {LandmarkModel::kInverseDepth, "inverse_depth"}}};
}

struct SlidingWindowOptions {
  int window_size = 10;              ///< keyframes kept after marginalization [-]
  int max_features = 150;            ///< feature trails in one optimization [-]
  int min_feature_keyframes = 2;     ///< keyframes that must observe a trail before it enters (3.5.2) [-]
  double pixel_noise_px = 1.0;       ///< isotropic observation noise σ [px] (3.4.3)
  double cauchy_scale = 1.0;         ///< Cauchy loss scale on the whitened residual (3.171) [-]
  double min_depth_m = 0.1;          ///< triangulated depths outside are not used [m]
  double max_depth_m = 200.0;        ///< [m]
  double max_imu_factor_dt_s = 10.0; ///< IMU factors spanning longer are left out (3.5.3) [s]
  double keyframe_parallax_px = 10.0;///< two-way marginalization threshold (3.6.3) [px]
  double outlier_threshold_px = 3.0; ///< observations reprojecting farther are removed after a solve [px]
  /// Triangulation drops observations reprojecting farther [px]; looser than the post-solve
  /// threshold because the poses it uses are not yet optimized (IMU-propagated guesses).
  double triangulation_threshold_px = 10.0;
  TrustRegionStrategy trust_region = TrustRegionStrategy::kDogleg;  ///< "dogleg" (C.2) or "lm"
  /// "native": WindowSolver (window_solver.h), a trust-region solver written for this problem's
  /// structure (same factors, same cost; docs/backend.md, "Solver"), ~2.5× faster; "ceres":
  /// Ceres' DENSE_SCHUR trust-region solver (the reference). Both serve both landmark models and
  /// honour trust_region and max_iterations.
  WindowSolverType solver = WindowSolverType::kNative;
  int max_iterations = 8;            ///< solver iterations per optimization [-]
  /// A solve stops when the cost changes by less than this fraction in one step [-] (Ceres'
  /// function_tolerance; both solvers).
  double function_tolerance = 1e-6;
  /// ... or when a step is shorter than this times |x| (all parameters, ambient) [-] (Ceres'
  /// parameter_tolerance; both solvers).
  double parameter_tolerance = 1e-8;
  /// Solver time limit [s]; 0 = none. A limit makes results depend on machine load, so offline
  /// (deterministic) runs keep 0.
  double max_solver_time_s = 0.0;
  bool use_marginalization = true;   ///< false: the oldest keyframe's information is discarded
  /// A trail anchored in the marginalized keyframe has all its residuals in the prior (3.6.4).
  /// false: its observations leave the window with it, and later observations of the feature start
  /// a new trail (consistent). true: re-anchor it in the next keyframe and keep using the same
  /// observations, as VINS-Mono does — they are then counted twice and the covariance is
  /// overconfident (docs/backend.md, "Consistency").
  bool reuse_marginalized_observations = false;
  /// Jacobians with respect to states held by the marginalization prior are evaluated at the
  /// prior's linearization point (factors/first_estimate.h).
  bool first_estimate_jacobians = false;
  /// "anchored_bearing": landmark [x, y, ρ] in its anchor camera with the anchor observation as a
  /// residual (consistent; factors/anchored_reprojection_factor.h). "inverse_depth": the thesis'
  /// one inverse depth along the anchor observation, which is then treated as exact (3.136).
  LandmarkModel landmark_model = LandmarkModel::kAnchoredBearing;
  MarginalizationOptions marginalization;
  GaugePriorOptions gauge;
  BiasPriorOptions bias_prior;

  template <class V>
  void visitFields(V& v) {
    v("window_size", window_size, "[-] keyframes in the window", Constraint::range(3, 100));
    v("max_features", max_features, "[-] feature trails per optimization", Constraint::range(1, 10000));
    v("min_feature_keyframes", min_feature_keyframes, "[-] observing keyframes before a trail is used",
      Constraint::range(2, 100));
    v("pixel_noise_px", pixel_noise_px, "[px] observation noise standard deviation", Constraint::positive());
    v("cauchy_scale", cauchy_scale, "[-] Cauchy loss scale on whitened residuals", Constraint::positive());
    v("min_depth_m", min_depth_m, "[m] smallest usable feature depth", Constraint::positive());
    v("max_depth_m", max_depth_m, "[m] largest usable feature depth", Constraint::positive());
    v("max_imu_factor_dt_s", max_imu_factor_dt_s, "[s] IMU factors spanning longer are dropped",
      Constraint::positive());
    v("keyframe_parallax_px", keyframe_parallax_px, "[px] parallax to marginalize the oldest keyframe",
      Constraint::nonNegative());
    v("outlier_threshold_px", outlier_threshold_px, "[px] reprojection error that removes an observation",
      Constraint::positive());
    v("triangulation_threshold_px", triangulation_threshold_px,
      "[px] reprojection error that excludes an observation from triangulation", Constraint::positive());
    v("trust_region", trust_region, "trust-region strategy");
    v("solver", solver, "native (structure-exploiting, fast) or ceres (reference)");
    v("max_iterations", max_iterations, "[-] solver iterations", Constraint::range(1, 1000));
    v("function_tolerance", function_tolerance, "[-] relative cost change that ends a solve",
      Constraint::positive());
    v("parameter_tolerance", parameter_tolerance, "[-] relative step length that ends a solve",
      Constraint::positive());
    v("max_solver_time_s", max_solver_time_s, "[s] solver time limit, 0 = none (deterministic)",
      Constraint::nonNegative());
    v("use_marginalization", use_marginalization, "marginalize instead of discarding old keyframes");
    v("reuse_marginalized_observations", reuse_marginalized_observations,
      "re-anchor marginalized trails and reuse their observations (VINS-Mono; double counts)");
    v("first_estimate_jacobians", first_estimate_jacobians,
      "linearize states held by the marginalization prior at the prior's point (consistency)");
    v("landmark_model", landmark_model,
      "anchored_bearing (anchor observation is a measurement) or inverse_depth (thesis 3.136, anchor exact)");
    v.section("marginalization", marginalization, "marginalization (3.6)");
    v.section("gauge", gauge, "gauge prior (4.2)");
    v.section("bias_prior", bias_prior, "prior on the first keyframe's IMU biases (not in the thesis: bias_prior.h)");
  }
  Status validate() const {
    if (min_depth_m >= max_depth_m) return Status::Error("min_depth_m must be < max_depth_m");
    return Status::Ok();
  }
};

/// One normalized-plane observation handed to the window.
struct WindowObservation {
  int cam_id = 0;
  int64_t feature_id = 0;
  Eigen::Vector2d xn = Eigen::Vector2d::Zero();  ///< undistorted normalized-plane point
};

/// Per-optimization diagnostics.
struct WindowSolveSummary {
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  int num_features = 0;          ///< trails in the problem
  int num_reprojection = 0;      ///< reprojection residuals
  /// IMU factors left out of the problem for spanning more than max_imu_factor_dt_s (3.5.3); the
  /// two-way marginalization keeps this 0 in a hover by capping the merged span.
  int num_long_imu_skipped = 0;
  double reprojection_rms_px = 0.0;  ///< RMS of the inlier reprojection residuals [px]
  int num_outliers = 0;          ///< trails that lost observations (or were removed) as outliers
  double solve_time_s = 0.0;     ///< Ceres-reported time (diagnostic only)
  double covariance_time_s = 0.0;  ///< latest-state covariance (4.1), wall clock (diagnostic only)
  double marginalization_time_s = 0.0;
  bool marginalized_oldest = false;
};

/// Information matrix H = JᵀJ of the window cost at the current estimate, in tangent
/// coordinates ordered [landmarks (num_landmark_params: 1 or 3 per trail), then per keyframe oldest
/// first:
/// δp (3), δθ (3), δv (3), δb_a (3), δb_ω (3)].
struct WindowInformation {
  Eigen::MatrixXd H;
  int num_landmark_params = 0;
};

class WindowSolver;

class SlidingWindow {
 public:
  /// cameras: calibration of each camera of the rig (extrinsics T_bc and focal lengths are used).
  SlidingWindow(const SlidingWindowOptions& options, const ImuOptions& imu_options,
                std::vector<CameraCalibration> cameras);
  ~SlidingWindow();
  SlidingWindow(const SlidingWindow&) = delete;
  SlidingWindow& operator=(const SlidingWindow&) = delete;

  /// Starts the window from initialized states (e.g. visual-inertial initialization): one state,
  /// observation list and (from the second on) the preintegration from the previous keyframe.
  /// Landmarks (world frame) seed the inverse depths; missing ones are triangulated.
  Status initialize(const std::vector<NavState>& states, const std::vector<std::vector<WindowObservation>>& obs,
                    std::vector<Preintegrator> imu_between, const std::map<int64_t, Eigen::Vector3d>& landmarks_w);

  /// Appends a keyframe: its observations, the preintegration from the previous keyframe, and an
  /// initial guess (e.g. IMU-propagated). Then the caller runs optimize() and marginalize().
  Status addKeyframe(const NavState& guess, const std::vector<WindowObservation>& obs,
                     std::optional<Preintegrator> imu_from_prev);

  /// One optimization of the whole window.
  Result<WindowSolveSummary> optimize();

  /// Two-way marginalization (3.6.3) once the window holds more than window_size keyframes.
  /// Returns whether the oldest keyframe was marginalized (false: the second newest was dropped,
  /// or nothing had to leave).
  Result<bool> marginalize();

  size_t size() const { return keyframes_.size(); }
  bool empty() const { return keyframes_.empty(); }
  /// State of keyframe k (0 = oldest).
  NavState state(size_t k) const;
  NavState latest() const { return state(keyframes_.size() - 1); }
  /// Covariance of the newest keyframe's [δp, δθ, δv, δb_a, δb_ω] (15×15) from the last
  /// optimization's Hessian (4.1), in the manifold's tangent coordinates.
  Result<Eigen::MatrixXd> latestCovariance() const;
  /// The window's information matrix at the current estimate, with or without the gauge
  /// prior (used to show the 4-DOF gauge freedom of 4.2, Figs. 4.1-4.2).
  Result<WindowInformation> information(bool with_gauge_prior);
  /// Number of trails with a landmark estimate.
  int numTrackedFeatures() const;
  /// Whether feature `feature_id` of camera `cam_id` has a trail in the window (an observation of
  /// it in the next keyframe extends that trail; otherwise the observation anchors a new one).
  bool hasTrail(int cam_id, int64_t feature_id) const;
  /// World-frame landmark positions of the trails in the last optimization (for diagnostics).
  std::map<int64_t, Eigen::Vector3d> landmarks() const;
  const SlidingWindowOptions& options() const { return options_; }
  /// Installs the policy that picks the trails of each optimization (trail_selector.h); null
  /// restores the default, LongestTrailsFirst.
  void setTrailSelector(std::unique_ptr<TrailSelector> selector);
  /// True while the gauge prior is in use (before the first marginalization).
  bool usesGaugePrior() const { return priors_.empty(); }

 private:
  struct Keyframe;
  struct Trail;
  struct Problem;

  bool triangulate(Trail& trail) const;
  /// Sets the trail's landmark from its point p_ci in the anchor camera (has_landmark = true).
  void setLandmark(Trail& trail, const Eigen::Vector3d& p_ci) const;
  void reanchor(Trail& trail, const Keyframe* leaving);
  double parallaxPx(const Keyframe& a, const Keyframe& b) const;
  Status marginalizeOldest();
  Status dropSecondNewest();
  /// The trails of the next optimization: the candidates, then the selector's choice.
  Result<std::vector<Trail*>> selectTrails();
  /// Builds the window's problem into p's Ceres problem, or into `native` when given.
  Status buildProblem(Problem& p, const std::vector<Trail*>& trails, bool gauge_prior, WindowSolver* native);
  Status solveCeres(const std::vector<Trail*>& trails, WindowSolveSummary& out);
  Status solveNative(const std::vector<Trail*>& trails, WindowSolveSummary& out);
  Result<Eigen::MatrixXd> hessian(Problem& p) const;
  Result<Eigen::MatrixXd> reducedStateInformation(Problem& p) const;
  std::unique_ptr<ceres::CostFunction> withFirstEstimates(std::unique_ptr<ceres::CostFunction> cost,
                                                          const std::vector<const double*>& blocks) const;

  SlidingWindowOptions options_;
  ImuOptions imu_options_;
  std::vector<CameraCalibration> cameras_;
  std::deque<std::unique_ptr<Keyframe>> keyframes_;
  std::map<std::pair<int, int64_t>, Trail> trails_;
  /// Marginalization priors (normally one; a prior that shares no block with what is being
  /// marginalized is carried over unchanged).
  std::vector<std::shared_ptr<const MarginalizationPrior>> priors_;
  /// Value of the gauge prior in the last optimization that used it.
  std::optional<Pose> gauge_pose_;
  Eigen::Vector3d bias_prior_acc_ = Eigen::Vector3d::Zero();   ///< centre of the bias prior
  Eigen::Vector3d bias_prior_gyro_ = Eigen::Vector3d::Zero();
  std::unique_ptr<TrailSelector> selector_;
  std::vector<TrailCandidate> candidates_;  ///< selectTrails' candidate list (buffers reused)
  std::unique_ptr<WindowSolver> native_;  ///< kept between optimizations (buffers reused)
  Eigen::MatrixXd last_hessian_latest_cov_;
  bool has_latest_cov_ = false;
  bool anchored_bearing_ = true;  ///< options_.landmark_model is "anchored_bearing"
};

}  // namespace msvio
