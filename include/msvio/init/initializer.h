#pragma once
/// @file Visual-inertial initialization (thesis 3.7, flowchart Fig. 3.5): excitation check,
/// SfM (3.7.1), gyroscope bias (3.7.2), velocity/gravity/scale (3.7.3) and the initial guess in
/// the level world frame (3.7.4). Failed attempts return a reason; the caller retries with the
/// next window.

#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "msvio/core/params.h"
#include "msvio/core/pose.h"
#include "msvio/core/status.h"
#include "msvio/core/time.h"
#include "msvio/imu/preintegrator.h"
#include "msvio/imu/propagator.h"
#include "msvio/init/sfm.h"
#include "msvio/init/vi_alignment.h"

namespace msvio {

struct InitializerOptions {
  /// A window whose mean accelerations (β_k / Δt_k) vary less than this is treated as static:
  /// initialization waits for motion instead of fitting gravity and scale to noise [m/s^2].
  double min_acc_excitation = 0.25;
  /// Initialization at rest (initializeAtRest, with synchronized stereo): the window counts as at
  /// rest while the median image motion of the features between its first and last keyframe
  /// stays below this [px].
  double rest_max_parallax_px = 1.0;
  SfmOptions sfm;
  AlignmentOptions alignment;

  template <class V>
  void visitFields(V& v) {
    v("min_acc_excitation", min_acc_excitation, "[m/s^2] acceleration std-dev needed to initialize",
      Constraint::nonNegative());
    v("rest_max_parallax_px", rest_max_parallax_px,
      "[px] stereo initialization at rest: largest median image motion over the window",
      Constraint::positive());
    v.section("sfm", sfm, "structure from motion (3.7.1)");
    v.section("alignment", alignment, "visual-inertial alignment (3.7.2-3.7.3)");
  }
};

/// One keyframe of the initialization window.
struct InitKeyframe {
  Timestamp t_ns = 0;
  SfmFrame observations;  ///< normalized-plane observations of the master camera
};

/// Why an attempt failed, so that the caller can log and decide (e.g. keep waiting at rest).
enum class InitFailure { kNone, kNotEnoughExcitation, kSfmFailed, kGyroBiasFailed, kAlignmentFailed };

struct InitResult {
  bool success = false;
  InitFailure failure = InitFailure::kNone;
  std::string message;                     ///< reason for failure, or a summary on success
  std::vector<NavState> states;            ///< one per keyframe, level world frame (3.7.4)
  std::map<int64_t, Eigen::Vector3d> landmarks_w;  ///< metric landmarks in the world frame
  double scale = 0.0;                      ///< SfM → metric scale
  double excitation = 0.0;                 ///< measured acceleration std-dev [m/s^2]
  double sfm_rms_px = 0.0;                 ///< SfM bundle adjustment RMS [px]
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d gravity_sfm = Eigen::Vector3d::Zero();  ///< gravity in the SfM frame
};

/// Std-dev over the window of the mean accelerations β_k / Δt_k of the preintegrations [m/s^2].
double accelerationExcitation(const std::vector<Preintegrator>& imu);

/// Runs one initialization attempt over `keyframes` (oldest first) with preintegrations
/// imu[k] between keyframes k and k+1 (repropagated in place with the estimated gyro bias).
/// T_bc: master camera extrinsics; focal_px: its focal length for pixel thresholds.
InitResult initialize(const std::vector<InitKeyframe>& keyframes, std::vector<Preintegrator>& imu, const Pose& T_bc,
                      double focal_px, const InitializerOptions& options);

/// Initialization at rest (beyond the thesis' 3.7, which needs motion for the scale): when the
/// metric depth comes from elsewhere — a synchronized stereo baseline (5.1.1) — a window without
/// motion is initialized as it is: every keyframe at the origin with zero velocity, attitude from
/// the mean accelerometer reading (gravity; yaw 0), gyroscope bias the mean gyroscope reading, the
/// accelerometer bias its component along gravity (|L_a â| − g; the rest is not separable from
/// the tilt), the preintegrations repropagated at these biases. Fails (kNotEnoughExcitation
/// kept as the reason for "moving") unless the accelerations vary less than min_acc_excitation
/// and the median image motion of the features common to the first and last keyframe is below
/// rest_max_parallax_px (focal_px: the camera's focal length). No landmarks: the caller
/// triangulates them from the stereo rays.
InitResult initializeAtRest(const std::vector<InitKeyframe>& keyframes, std::vector<Preintegrator>& imu,
                            double focal_px, const InitializerOptions& options);

}  // namespace msvio
