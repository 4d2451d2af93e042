#pragma once
/// @file Parameters of the sliding-window estimator (sliding_window.h).

#include <array>

#include "msvio/backend/factors/bias_prior_options.h"
#include "msvio/backend/factors/calibration_prior_options.h"
#include "msvio/backend/factors/gauge_prior_options.h"
#include "msvio/backend/marginalization_options.h"
#include "msvio/backend/trail_selection_options.h"
#include "msvio/backend/window_solver_options.h"
#include "msvio/core/params.h"
#include "msvio/core/status.h"

namespace msvio {

/// Which solver minimizes the window cost (SlidingWindowOptions::solver).
enum class WindowSolverType {
  kNative,  ///< WindowSolver (window_solver.h), structured for this problem
  kCeres,   ///< Ceres' DENSE_SCHUR trust-region solver (the reference)
};
constexpr std::array<EnumName<WindowSolverType>, 2> enumNames(WindowSolverType) {
  return {{{WindowSolverType::kNative, "native"}, {WindowSolverType::kCeres, "ceres"}}};
}

/// Parameterization of a trail's landmark in its anchor keyframe.
enum class LandmarkModel {
  /// [x, y, ρ] with the anchor observation as a residual (factors/anchored_reprojection_factor.h).
  kAnchoredBearing,
  /// The thesis' single inverse depth along the anchor observation, treated as exact (3.136).
  kInverseDepth,
};
constexpr std::array<EnumName<LandmarkModel>, 2> enumNames(LandmarkModel) {
  return {{{LandmarkModel::kAnchoredBearing, "anchored_bearing"},
           {LandmarkModel::kInverseDepth, "inverse_depth"}}};
}

struct SlidingWindowOptions {
  int window_size = 10;                ///< keyframes kept after marginalization [-]
  int max_features = 150;              ///< feature trails in one optimization [-]
  int min_feature_keyframes = 2;       ///< keyframes that must observe a trail before it enters (3.5.2) [-]
  double pixel_noise_px = 1.0;         ///< isotropic observation noise σ [px] (3.4.3)
  double cauchy_scale = 1.0;           ///< Cauchy loss scale on the whitened residual (3.171) [-]
  double min_depth_m = 0.1;            ///< triangulated depths outside are not used [m]
  double max_depth_m = 200.0;          ///< [m]
  double max_imu_factor_dt_s = 10.0;   ///< IMU factors spanning longer are left out (3.5.3) [s]
  /// Two-way marginalization threshold (3.6.3) on the mean parallax between the two newest
  /// keyframes [px].
  double keyframe_parallax_px = 10.0;
  /// true: the parallax is translation-only — each observation is first rotated with the estimated
  /// relative rotation, so a yaw in hover does not push the excited keyframes out — and the newest
  /// keyframe must stay visually tied to the older ones before the second newest is dropped.
  /// Default false (raw parallax, the thesis' pixel criterion): measured on the oracle room
  /// flights, translation-only parallax at 10 px put the velocity/pos+yaw NEES above 2x its dof
  /// on 3 of 5 seeds (3 px: 2 of 5, and the 60 s hover's scale error 0.095), because far fewer
  /// oldest keyframes are marginalized in flight; raw parallax keeps all 5 inside. The long-hover
  /// test (60 s of yaw turns) needs it on (docs/backend.md, "Two-way marginalization").
  bool parallax_without_rotation = false;
  double outlier_threshold_px = 3.0;   ///< observations reprojecting farther are removed after a solve [px]
  /// Triangulation drops observations reprojecting farther [px]; looser than the post-solve
  /// threshold because the poses it uses are not yet optimized (IMU-propagated guesses).
  double triangulation_threshold_px = 10.0;
  /// A trail with a synchronized stereo observation at its anchor keyframe (5.1.1) takes its first
  /// depth from that pair alone when the two rays are at least this far apart; otherwise (a far
  /// point) it is triangulated over all its observations as usual [deg].
  double stereo_min_parallax_deg = 0.5;
  TrustRegionStrategy trust_region = TrustRegionStrategy::kDogleg;  ///< "dogleg" (C.2) or "lm"
  /// "native": WindowSolver (window_solver.h), a trust-region solver written for this problem's
  /// structure (same factors, same cost; docs/backend.md, "Solver"), ~2.5× faster; "ceres":
  /// Ceres' DENSE_SCHUR trust-region solver (the reference). Both serve both landmark models and
  /// honour trust_region and max_iterations.
  WindowSolverType solver = WindowSolverType::kNative;
  int max_iterations = 8;  ///< solver iterations per optimization [-]
  /// A solve stops when the cost changes by less than this fraction in one step [-] (Ceres'
  /// function_tolerance; both solvers).
  double function_tolerance = 1e-6;
  /// ... or when a step is shorter than this times |x| (all parameters, ambient) [-] (Ceres'
  /// parameter_tolerance; both solvers).
  double parameter_tolerance = 1e-8;
  /// Solver time limit [s]; 0 = none. A limit makes results depend on machine load, so offline
  /// (deterministic) runs keep 0.
  double max_solver_time_s = 0.0;
  bool use_marginalization = true;  ///< false: the oldest keyframe's information is discarded
  /// A trail anchored in the marginalized keyframe has all its residuals in the prior (3.6.4).
  /// false: its observations leave the window with it, and later observations of the feature start
  /// a new trail (consistent). true: re-anchor it in the next keyframe and keep using the same
  /// observations, as VINS-Mono does — they are then counted twice and the covariance is
  /// overconfident (docs/backend.md, "Consistency").
  bool reuse_marginalized_observations = false;
  /// true: only trails that took part in the last solve enter the marginalization prior; a trail
  /// beyond the max_features selected ones (triangulated, never optimized nor outlier-checked)
  /// instead loses its anchor observation with the keyframe and continues. On by default since
  /// session 9 (docs/backend.md, "Two-way marginalization"): hybrid real-IMU flight 0.0269 ->
  /// 0.0254 m, realistic-error simulator (3 seeds) 0.0344 -> 0.0325 m, ideal simulator (5 seeds)
  /// 0.0163 -> 0.0164 m; the lights-off re-initialization's short second segment 0.034 -> 0.044 m.
  bool marginalize_only_solved_trails = true;
  /// Marginalizing the oldest keyframe takes the trails anchored in it into the prior (3.6.4);
  /// when fewer than this many trails (>= min_feature_keyframes observers) would stay in the
  /// window, the longest ones still tracked instead drop their anchor observation and continue.
  /// 0: the thesis' rule always — after an initialization, which anchors nearly every trail in the
  /// first keyframe, the window then loses all of them (hybrid real-IMU flight: 148 -> 0 trails,
  /// a reset 0.2 s after the first initialization, ATE 0.084 m; with 20: no reset, 0.037 m) [-].
  int min_trails_after_marginalization = 20;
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
  OnlineCalibrationOptions calibration;
  /// Which max_features trails each optimization uses (trail_selection_options.h); the window
  /// itself only knows `longest`, the owner installs the others (selection/make_trail_selector.h).
  TrailSelectionOptions selection;
  /// How an observation made away from its keyframe's time (WindowObservation::dt_s) gets its
  /// pose: false — interpolated between the keyframes that bracket that time (App. F; Ceres solver
  /// only); true — the keyframe's own state propagated with the IMU samples across the gap
  /// (SlidingWindow::observationOffset; both solvers). Set by the estimator from
  /// estimator.multicamera.interpolation (imu), not a config key.
  bool observation_pose_from_imu = false;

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
    v("parallax_without_rotation", parallax_without_rotation,
      "[bool] two-way criterion on translation-only parallax (rotation removed) with a visual-tie guard");
    v("outlier_threshold_px", outlier_threshold_px, "[px] reprojection error that removes an observation",
      Constraint::positive());
    v("triangulation_threshold_px", triangulation_threshold_px,
      "[px] reprojection error that excludes an observation from triangulation", Constraint::positive());
    v("stereo_min_parallax_deg", stereo_min_parallax_deg,
      "[deg] a stereo pair at the anchor gives a trail's first depth when its rays are this far apart",
      Constraint::range(0.0, 90.0));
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
    v("marginalize_only_solved_trails", marginalize_only_solved_trails,
      "[bool] only trails of the last solve enter the marginalization prior (others lose their anchor observation)");
    v("min_trails_after_marginalization", min_trails_after_marginalization,
      "[-] trails kept in the window at a marginalization (the longest tracked ones drop their anchor observation "
      "instead of entering the prior); 0 = none", Constraint::range(0, 10000));
    v("reuse_marginalized_observations", reuse_marginalized_observations,
      "re-anchor marginalized trails and reuse their observations (VINS-Mono; double counts)");
    v("first_estimate_jacobians", first_estimate_jacobians,
      "linearize states held by the marginalization prior at the prior's point (consistency)");
    v("landmark_model", landmark_model,
      "anchored_bearing (anchor observation is a measurement) or inverse_depth (thesis 3.136, anchor exact)");
    v.section("marginalization", marginalization, "marginalization (3.6)");
    v.section("gauge", gauge, "gauge prior (4.2)");
    v.section("bias_prior", bias_prior,
              "prior on the first keyframe's IMU biases (not in the thesis: bias_prior.h)");
    v.section("calibration", calibration, "online camera-IMU calibration (App. E)");
    v.section("selection", selection, "which trails enter each optimization, budget max_features (3.5.2, Ch. 6)");
  }
  Status validate() const {
    if (min_depth_m >= max_depth_m) return Status::Error("min_depth_m must be < max_depth_m");
    if ((calibration.estimate_extrinsics || calibration.estimate_time_offset) &&
        landmark_model != LandmarkModel::kAnchoredBearing) {
      return Status::Error(
          "calibration.estimate_extrinsics / estimate_time_offset need landmark_model: anchored_bearing");
    }
    return Status::Ok();
  }
};

}  // namespace msvio
