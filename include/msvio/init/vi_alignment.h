#pragma once
/// @file Visual-inertial alignment for initialization (thesis 3.7.2-3.7.4):
/// gyroscope bias from SfM vs preintegrated rotations, then body velocities, gravity and metric
/// scale by linear least squares with gravity-magnitude refinement, then the level world frame.
///
/// Sign convention: here g is the gravity vector itself (pointing down, |g| ≈ 9.81) expressed in
/// the SfM frame, consistent with the preintegration α = R_i^T (p_j − p_i − v_i ΔT − ½ g ΔT²).
/// The thesis's (3.229)-(3.233) use the opposite sign for g_c; the equations below are the same
/// system with g_c = −g.

#include <map>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "msvio/core/params.h"
#include "msvio/core/pose.h"
#include "msvio/core/status.h"
#include "msvio/imu/preintegrator.h"
#include "msvio/imu/propagator.h"

namespace msvio {

struct AlignmentOptions {
  int gravity_refinement_iterations = 4;    ///< tangent-sphere refinement passes (3.232)-(3.234) [-]
  /// Reject when the unconstrained gravity estimate's magnitude is this far from |g| [m/s^2].
  double gravity_magnitude_tolerance = 2.0;
  int gyro_bias_iterations = 2;             ///< relinearize + repropagate passes of 3.7.2 [-]
  double max_gyro_bias = 0.2;               ///< reject a larger gyroscope bias estimate [rad/s]

  template <class V>
  void visitFields(V& v) {
    v("gravity_refinement_iterations", gravity_refinement_iterations, "[-] gravity refinement passes",
      Constraint::range(1, 100));
    v("gravity_magnitude_tolerance", gravity_magnitude_tolerance,
      "[m/s^2] allowed |g| error of the unconstrained solution", Constraint::positive());
    v("gyro_bias_iterations", gyro_bias_iterations, "[-] gyroscope bias passes", Constraint::range(1, 10));
    v("max_gyro_bias", max_gyro_bias, "[rad/s] largest plausible gyroscope bias", Constraint::positive());
  }
};

/// Solves (3.225)-(3.227) for the gyroscope bias given body orientations q_k (any common frame,
/// k = 0..n−1) and the preintegrations imu[k] between k and k+1; repropagates every
/// preintegration with the new bias (3.7.2). Returns the bias estimate.
Result<Eigen::Vector3d> estimateGyroBias(const std::vector<Eigen::Quaterniond>& q_body,
                                         std::vector<Preintegrator>& imu, const AlignmentOptions& options);

struct VelocityGravityScale {
  std::vector<Eigen::Vector3d> v_body;  ///< body-frame velocity of each keyframe [m/s]
  Eigen::Vector3d g = Eigen::Vector3d::Zero();  ///< gravity in the SfM frame [m/s^2]
  double scale = 0.0;                           ///< metric scale of the SfM positions [-]
};

/// Linear least squares (3.228)-(3.231) then gravity-magnitude refinement (3.232)-(3.234).
/// R_k: body orientations in the SfM frame; p_c: SfM (scaled) camera positions; p_bc: camera
/// position in the body frame. Fails on non-positive scale or implausible gravity.
Result<VelocityGravityScale> estimateVelocityGravityScale(const std::vector<Eigen::Matrix3d>& R_k,
                                                          const std::vector<Eigen::Vector3d>& p_c,
                                                          const Eigen::Vector3d& p_bc,
                                                          const std::vector<Preintegrator>& imu,
                                                          double gravity_magnitude, const AlignmentOptions& options);

/// Level world frame of 3.7.4: z up along −g, origin and heading of the first keyframe's body.
/// Returns T_w_sfm (world ← SfM frame, metric) given the SfM-frame metric pose of body 0.
Pose levelWorldFromSfm(const Eigen::Vector3d& g_sfm, const Pose& T_sfm_b0);

}  // namespace msvio
