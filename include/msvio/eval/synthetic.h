#pragma once
/// @file Synthetic trajectories with known answers, for the evaluation tests and `msvio demo`
/// (until the estimator exists, the demo evaluates a synthetic estimate).

#include <cstdint>

#include "msvio/core/params.h"
#include "msvio/core/pose.h"
#include "msvio/io/trajectory_io.h"

namespace msvio::eval {

/// Analytic flight inside a 5 x 5 x 3 m room: Lissajous position around (2.5, 2.5, 1.5) m,
/// attitude of a multirotor (body z along the specific force a + g e_z), smoothly varying yaw.
/// Pose at time t [s] since the start.
Pose roomFlightPose(double t);

/// roomFlightPose sampled at `rate` [Hz] for `duration` [s], first stamp t0_ns.
Trajectory roomFlightTrajectory(double duration, double rate, Timestamp t0_ns);

/// How the synthetic estimate departs from the truth.
struct SyntheticEstimateOptions {
  double rate = 100.0;                 ///< [Hz] estimate rate
  double time_offset = 0.030;          ///< [s] t_gt = t_est + offset (estimate stamps are early)
  double frame_yaw = 0.7;              ///< [rad] yaw of the estimate's world frame w.r.t. ground truth
  Eigen::Vector3d frame_translation = Eigen::Vector3d(-1.2, 0.4, -0.3);  ///< [m] of that frame
  double position_random_walk = 1.5e-2;  ///< [m/sqrt(s)] horizontal position drift (z: half)
  double yaw_random_walk = 2.0e-3;     ///< [rad/sqrt(s)] yaw drift about gravity
  double position_noise = 3e-3;        ///< [m] white position noise per pose
  double rotation_noise = 5e-4;        ///< [rad] white rotation noise per pose (body frame)

  template <class V>
  void visitFields(V& v) {
    v("rate", rate, "[Hz] estimate rate", Constraint::positive());
    v("time_offset", time_offset, "[s] offset added to estimate stamps to get ground-truth time");
    v("frame_yaw", frame_yaw, "[rad] yaw of the estimate frame");
    v("frame_translation", frame_translation, "[m] translation of the estimate frame");
    v("position_random_walk", position_random_walk, "[m/sqrt(s)] position drift", Constraint::nonNegative());
    v("yaw_random_walk", yaw_random_walk, "[rad/sqrt(s)] yaw drift", Constraint::nonNegative());
    v("position_noise", position_noise, "[m] white position noise", Constraint::nonNegative());
    v("rotation_noise", rotation_noise, "[rad] white rotation noise", Constraint::nonNegative());
  }
};

/// A synthetic estimate and the covariance that describes its error exactly.
struct SyntheticEstimate {
  Trajectory estimate;               ///< in the estimate's own frame and clock
  io::CovarianceSeries covariance;   ///< [δp world (estimate frame), δθ body], per estimate pose
  Pose T_est_gt;                     ///< the frame transform applied: x_est = T_est_gt x_gt
};

/// Samples `duration` s of the room flight (ground-truth clock from t0_ns) as an estimate:
/// truth → drift (random walks from zero at the first pose) and noise → frame change → clock
/// shift. Deterministic for a given seed.
SyntheticEstimate makeSyntheticEstimate(double duration, Timestamp t0_ns, const SyntheticEstimateOptions& options,
                                        uint64_t seed);

}  // namespace msvio::eval
