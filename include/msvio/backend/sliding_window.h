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
#include <set>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "msvio/backend/factors/bias_prior.h"
#include "msvio/backend/factors/gauge_prior.h"
#include "msvio/backend/factors/interpolated_reprojection_factor.h"
#include "msvio/backend/marginalization.h"
#include "msvio/backend/sliding_window_options.h"
#include "msvio/backend/trail_selector.h"
#include "msvio/core/params.h"
#include "msvio/core/pose.h"
#include "msvio/core/status.h"
#include "msvio/core/time.h"
#include "msvio/imu/imu_options.h"
#include "msvio/imu/preintegrator.h"
#include "msvio/imu/propagator.h"
#include "msvio/sensors/calibration.h"
#include "msvio/sensors/imu_intrinsics.h"

namespace msvio {

/// One normalized-plane observation handed to the window.
struct WindowObservation {
  int cam_id = 0;
  int64_t feature_id = 0;
  Eigen::Vector2d xn = Eigen::Vector2d::Zero();  ///< undistorted normalized-plane point
  /// Normalized-plane velocity (E.16) [1/s]; used only when the time offset is estimated. NaN =
  /// unknown (a track's first frame): the window then uses the forward difference to the trail's
  /// next keyframe observation, so that no observation is pinned to its keyframe's time.
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();
  /// A synchronized stereo match (5.1.1): camera cam_id's observation of camera landmark_cam's
  /// feature feature_id at the same keyframe — one more ray of that trail, not a trail of its own.
  /// −1: cam_id's own feature.
  int landmark_cam = -1;
  /// Pose interpolation (App. F, multicamera.interpolation: pose): the observation was made at the
  /// keyframe's time + dt_s (IMU clock) [s]; the window takes it at the pose interpolated between
  /// the keyframes that bracket that time (factors/interpolated_reprojection_factor.h). 0: at the
  /// keyframe. Needs window.solver: ceres and no online calibration.
  double dt_s = 0.0;
  /// Extra σ of xn beyond the pixel noise, normalized plane [-] (an interpolated pseudo-observation's
  /// estimated error, multicamera.interpolation_noise): the factors weight it by
  /// σ² = pixel_noise_px² + (f_x σ)². 0: the pixel noise alone.
  double sigma_xn = 0.0;
  /// Shi-Tomasi score of the observation (FeatureObservation::quality) [-]; 0: unknown. Carried to
  /// TrailCandidate::quality for the feature-quality weights p_l of the selection (6.7).
  double quality = 0.0;
};

/// Per-optimization diagnostics.
struct WindowSolveSummary {
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
  int num_features = 0;          ///< trails in the problem
  std::vector<int> features_per_camera;  ///< of them, per camera (index = cam_id)
  /// The trails in the problem, (cam_id, feature id), sorted (the selection's choice, Ch. 6).
  std::vector<std::pair<int, int64_t>> selected;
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
  /// time_offset_s: the master camera's time-offset estimate the keyframe's stamp was fixed with
  /// (d_i of E.19); default: the window's current estimate.
  Status addKeyframe(const NavState& guess, const std::vector<WindowObservation>& obs,
                     std::optional<Preintegrator> imu_from_prev, std::optional<double> time_offset_s = std::nullopt);

  /// Adds observations to the window keyframe stamped t_ns (a secondary camera's pseudo-keyframe
  /// that completed after the keyframe entered the window, thesis 5.3.2); new trails start there.
  /// An observation that would precede its trail's anchor, or whose feature the keyframe already
  /// holds, is skipped. Returns the observations added (0: no keyframe at t_ns any more).
  Result<int> addObservations(Timestamp t_ns, const std::vector<WindowObservation>& obs);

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
  /// The camera whose observations decide which keyframe leaves the window (two-way
  /// marginalization's parallax, 3.6.3): with several cameras the master's (5.3.5); −1 (default):
  /// every camera's observations.
  void setParallaxCamera(int cam_id) { parallax_camera_ = cam_id; }
  /// True while the gauge prior is in use (before the first marginalization).
  bool usesGaugePrior() const { return priors_.empty(); }

  /// Camera `cam`'s calibration: the rig's, or the online estimate (options().calibration).
  CameraCalibrationEstimate calibration(int cam) const;
  /// Starts camera `cam` from `c` (e.g. the previous window's estimate after a reset): the value
  /// and the centre of the first window's calibration prior. Before initialize().
  Status setCalibration(int cam, const CameraCalibrationEstimate& c);
  /// The accelerometer scale correction s, L_a' = (I + diag(s)) L_a (zero unless estimated).
  Eigen::Vector3d accScale() const { return Eigen::Map<const Eigen::Vector3d>(acc_scale_); }
  /// σ of accScale() from the last optimization's covariance (zero unless estimated).
  const Eigen::Vector3d& accScaleSigma() const { return acc_scale_sigma_; }
  /// Starts the scale at s (and centres its first-window prior there). Before initialize().
  Status setAccScale(const Eigen::Vector3d& s);
  /// The IMU intrinsics the window uses (B.3): imu.L_a, imu.L_w, with the accelerometer scale or
  /// the full correction applied when estimated (options().calibration.imu_intrinsics), and σ of
  /// [l_a; l_ω] from the last optimization's covariance (acc_scale: the scale's σ times the row of
  /// the nominal L_a; zero where nothing is estimated).
  ImuIntrinsicsEstimate imuIntrinsics() const;
  /// Starts the full intrinsics (imu_intrinsics: full) at c's L_a, L_ω (e.g. the previous window's
  /// estimate after a reset), and centres their first-window prior there. Before initialize().
  Status setImuIntrinsics(const ImuIntrinsicsEstimate& c);

 private:
  struct Keyframe;
  struct Trail;
  struct Problem;

  bool triangulate(Trail& trail) const;
  /// One ray of a triangulation: the observation xn of a camera at T_ja from the anchor camera.
  struct TriangulationView {
    Pose T_ja;
    Eigen::Vector2d xn;
    double fx;  ///< of the observing camera, for the pixel thresholds [px]
  };
  /// Multi-view DLT of p_a (anchor camera frame; views[0]: the anchor's own observation) with a
  /// second pass without the views reprojecting beyond triangulation_threshold_px.
  bool triangulateViews(const std::vector<TriangulationView>& views, Eigen::Vector3d& p_a) const;
  /// A stereo match (WindowObservation::landmark_cam) as a cross-camera ray of its trail in kf;
  /// false when kf does not observe the trail with the landmark camera or already has the ray.
  bool addCrossObservation(Keyframe& kf, const WindowObservation& o);
  /// Keyframe kf's own observation o of trail `key`: its point, and its time, extra σ and
  /// velocity where it has them.
  void storeObservation(Keyframe& kf, const std::pair<int, int64_t>& key, const WindowObservation& o) const;
  static void addQuality(Trail& t, const WindowObservation& o);
  /// Gives every observation of the trail that has no velocity one (time offset estimated only).
  void fillMissingVelocities(const Trail& trail);
  /// Sets the trail's landmark from its point p_ci in the anchor camera (has_landmark = true).
  void setLandmark(Trail& trail, const Eigen::Vector3d& p_ci) const;
  void reanchor(Trail& trail, const Keyframe* leaving);
  /// The window keyframes bracketing time t_k + dt of keyframe k's observation (F.3-F.5: the two
  /// nearest outside the window's span) as PoseInterpolation over keyframe indices; nullopt when
  /// the observation is at its keyframe (dt = 0) or the window has one keyframe.
  std::optional<PoseInterpolation> observationBracket(const Keyframe& kf, const std::pair<int, int64_t>& key) const;
  /// The same bracket for an arbitrary time t (IMU clock); nullopt with one keyframe.
  std::optional<PoseInterpolation> bracketAt(Timestamp t_ns) const;
  /// The body pose of keyframe kf's observation of trail `key`: its keyframe's, the pose
  /// interpolated at the observation's time (App. F), or (observation_pose_from_imu) the
  /// keyframe's pose times observationOffset.
  Pose observationPose(const Keyframe& kf, const std::pair<int, int64_t>& key) const;
  /// observation_pose_from_imu: T_{b_k b_t}, the body motion from keyframe kf's time to that of
  /// its observation of `key` (identity when they coincide) — the keyframe's velocity and the
  /// IMU samples across the gap, at kf's bias estimate (offsetAt).
  Pose observationOffset(const Keyframe& kf, const std::pair<int, int64_t>& key) const;
  Pose offsetAt(const Keyframe& kf, double dt_s) const;
  size_t indexOf(const Keyframe* kf) const;
  double parallaxPx(const Keyframe& a, const Keyframe& b) const;
  Status marginalizeOldest();
  /// Trails anchored in k0 (the leaving keyframe) that stay out of the prior so that the window
  /// keeps SlidingWindowOptions::min_trails_after_marginalization trails (marginalizeOldest).
  std::set<std::pair<int, int64_t>> trailsKeptOutOfThePrior(const Keyframe& k0) const;
  Status dropSecondNewest();
  /// The trails of the next optimization: the candidates, then the selector's choice.
  Result<std::vector<Trail*>> selectTrails();
  // The window problem (sliding_window_solve.cpp): its terms, the two descriptions (the solve's and
  // marginalization's), and the three consumers.
  void describeKeyframeBlocks(Problem& p) const;
  int calibrationBlock(Problem& p, int cam, bool extrinsic);
  int accScaleBlock(Problem& p);
  int imuIntrinsicsBlock(Problem& p);  ///< the full intrinsics correction [δl_a; δl_ω] (15)
  int euclideanGlobalBlock(Problem& p, double* address, int size);
  /// The current L_a, L_ω of the full intrinsics (nominal + correction, B.52-B.53).
  void fullIntrinsics(Eigen::Matrix3d* L_a, Eigen::Matrix3d* L_w) const;
  void describeImuFactor(Problem& p, int k, bool repropagate);
  Status describeTrail(Problem& p, Trail& t);
  void describeFirstWindowPriors(Problem& p, bool refresh_gauge);
  Status describePrior(Problem& p, const std::shared_ptr<const MarginalizationPrior>& prior);
  /// The solve's problem: every IMU factor, the trails, the priors; first-window priors
  /// (gauge, bias, calibration) while there is no marginalization prior.
  Status describeSolve(Problem& p, const std::vector<Trail*>& trails, bool gauge_prior);
  /// What marginalizing k0 = keyframes_.front() takes: the priors that hold k0, the first-window
  /// priors (first marginalization), the IMU factor k0 → k1 and the trails (anchored in k0).
  Status describeMarginalization(Problem& p, const std::vector<Trail*>& trails);
  Status toCeres(Problem& p);
  Status toNative(Problem& p, WindowSolver& solver);
  Status toMarginalizationBuilder(const Problem& p, MarginalizationBuilder& builder) const;
  /// Writes the solution back: landmarks (and, from the native solver, states and calibration).
  void readSolution(const Problem& p, const WindowSolver* native);
  Pose extrinsic(int cam) const;  ///< the current T_ic of camera cam (estimate or rig value)
  bool estimatesCalibration() const { return options_.calibration.any(); }
  Status solveCeres(const std::vector<Trail*>& trails, WindowSolveSummary& out);
  Status solveNative(const std::vector<Trail*>& trails, WindowSolveSummary& out);
  Result<Eigen::MatrixXd> hessian(Problem& p) const;
  /// Ceres path: the state information with the landmarks eliminated, [globals | 15 per keyframe].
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
  /// Value of the gauge prior in the last optimization that used it, and the keyframe it holds
  /// (GaugePriorOptions::keyframe; until the first marginalization carries it into the prior).
  std::optional<Pose> gauge_pose_;
  const Keyframe* gauge_kf_ = nullptr;
  Eigen::Vector3d bias_prior_acc_ = Eigen::Vector3d::Zero();   ///< centre of the bias prior
  Eigen::Vector3d bias_prior_gyro_ = Eigen::Vector3d::Zero();
  std::unique_ptr<TrailSelector> selector_;
  std::vector<TrailCandidate> candidates_;  ///< selectTrails' candidate list (buffers reused)
  std::unique_ptr<WindowSolver> native_;  ///< kept between optimizations (buffers reused)
  /// Per camera: the calibration blocks' storage (stable addresses: the vector is never resized)
  /// and the centre of the first window's calibration prior.
  /// The calibration blocks' σ (CameraCalibrationEstimate::sigma, accScaleSigma) from the global
  /// blocks' covariance of the last solve.
  void readCalibrationSigma(const Problem& p, const Eigen::MatrixXd& global_cov);
  struct CalibrationState {
    double T_ic[7] = {0, 0, 0, 0, 0, 0, 1};  // p, q (x y z w)
    double time_offset_s[1] = {0.0};
    CameraCalibrationEstimate prior_mean;
    Eigen::Matrix<double, 7, 1> sigma = Eigen::Matrix<double, 7, 1>::Zero();  // of the last solve
  };
  std::vector<CalibrationState> calib_;
  double acc_scale_[3] = {0.0, 0.0, 0.0};  ///< accelerometer scale block (B.3)
  Eigen::Vector3d acc_scale_prior_mean_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d acc_scale_sigma_ = Eigen::Vector3d::Zero();
  double imu_intrinsics_[kImuIntrinsicsDim] = {};  ///< full intrinsics block [δl_a; δl_ω] (B.3)
  ImuIntrinsicsVector imu_intrinsics_prior_mean_ = ImuIntrinsicsVector::Zero();
  ImuIntrinsicsVector imu_intrinsics_sigma_ = ImuIntrinsicsVector::Zero();
  Eigen::MatrixXd last_hessian_latest_cov_;
  bool has_latest_cov_ = false;
  bool anchored_bearing_ = true;  ///< options_.landmark_model is "anchored_bearing"
  int parallax_camera_ = -1;      ///< setParallaxCamera
};

}  // namespace msvio
