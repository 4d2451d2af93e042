#pragma once
/// @file What the odometry manager publishes (thesis 4.4): one stream of states, at keyframe
/// rate (after an optimization, with a covariance) and at IMU rate (propagated), each tagged with
/// the estimator status and the tracking segment it belongs to.

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "msvio/core/time.h"
#include "msvio/imu/propagator.h"
#include "msvio/odom/odometry_fsm.h"
#include "msvio/odom/odometry_source.h"
#include "msvio/sensors/calibration.h"
#include "msvio/sensors/imu_intrinsics.h"

namespace msvio {

enum class EstimatorStatus { kWaitingForMotion, kInitializing, kTracking, kLost };
const char* toString(EstimatorStatus s);

/// The online calibration at a keyframe (App. E, B.3; issue 12's full-state output): each
/// camera's extrinsic in the body frame (T_bc, in CameraCalibrationEstimate::T_ic's place) and
/// time offset, with their σ, the accelerometer scale correction with its σ (zero unless
/// estimated), and the IMU intrinsics L_a, L_ω in use with their σ (the nominal ones, σ zero,
/// unless estimated).
struct CalibrationOutput {
  std::vector<CameraCalibrationEstimate> cameras;
  Eigen::Vector3d acc_scale = Eigen::Vector3d::Zero();
  Eigen::Vector3d acc_scale_sigma = Eigen::Vector3d::Zero();
  ImuIntrinsicsEstimate imu_intrinsics;
};

/// One published state: at keyframe rate (after an optimization) or IMU rate (propagated).
struct OdometryOutput {
  Timestamp t_ns = 0;
  NavState state;
  /// Covariance of [δp, δθ, δv, δb_a, δb_ω] of the newest keyframe (4.1); empty at IMU rate.
  Eigen::MatrixXd covariance;
  EstimatorStatus status = EstimatorStatus::kInitializing;
  /// Tracking segment (0, 1, ...): a new one starts at every (re-)initialization. Each segment
  /// has its own level world frame (origin and yaw of its first keyframe, 3.7.4).
  int segment = 0;
  /// At keyframe rate while the camera calibration or the accelerometer scale is estimated
  /// online; null otherwise (shared: the IMU-rate outputs never copy it).
  std::shared_ptr<const CalibrationOutput> calibration;
  /// With the auxiliary estimator (docs/aux.md): the source of this row and the state machine's
  /// state (4.4.1). Without it: kWindow and none.
  OdometrySource source = OdometrySource::kWindow;
  std::optional<OdometryState> odometry_state;
};

/// A stretch of continuous tracking between two (re-)initializations.
struct TrackingSegment {
  int index = 0;
  Timestamp t_begin_ns = 0;  ///< first published keyframe [ns]
  Timestamp t_end_ns = 0;    ///< last published keyframe [ns]
  int keyframes = 0;         ///< keyframe states published in it
  Timestamp t_reset_ns = 0;  ///< when the failure was detected (0: not ended by a reset) [ns]
  std::string end_reason;    ///< why it ended (the reset message); empty while open / at the end
};

}  // namespace msvio
