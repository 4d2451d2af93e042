#pragma once
/// @file The ground truth's own gravity direction, measured with the IMU recorded alongside it,
/// and the levelling of the ground truth's world frame by it.
///
/// Why: a motion-capture world frame is levelled by hand (EuRoC V1_01's Vicon frame is tilted
/// 0.18° from the gravity its own IMU measures), while a VIO estimate's world is levelled by
/// gravity. A 4-DOF alignment (H.7-H.12, H.4) turns only about the vertical, so that tilt stays in
/// every attitude error and in the tilt NEES although the estimator did not make it; an SE(3)
/// alignment removes it but also absorbs the estimator's own tilt drift. Levelling the reference by
/// its measured gravity removes only the reference's tilt.
///
/// Model: the ground truth's positions obey p̈ = g + R_wb (a_m − b_a) with the IMU's specific force
/// a_m and a constant accelerometer bias b_a. Over [t0, t0 + 2T] the second difference of positions
/// is the tent-weighted integral of p̈ (exact for any p(t)):
///   p(t0 + 2T) − 2 p(t0 + T) + p(t0) = ∫ w(t) p̈(t) dt,  w(t) = T − |t − t0 − T|,  ∫ w = T²,
/// which is linear in (g, b_a). Stacking windows gives a 6-unknown least-squares problem. Only
/// positions and rotations of the ground truth are used (no velocity, no differentiation), and the
/// ground truth must be the pose of the IMU's frame (EuRoC state_groundtruth_estimate0 is; vicon0
/// is the marker frame and is refused by evaluateFiles).

#include <vector>

#include <Eigen/Core>

#include "msvio/core/measurements.h"
#include "msvio/core/params.h"
#include "msvio/core/pose.h"
#include "msvio/core/status.h"
#include "msvio/io/trajectory_io.h"

namespace msvio::eval {

struct ReferenceGravityOptions {
  double window = 1.0;    ///< [s] T: each second difference spans 2T
  double stride = 0.5;    ///< [s] between window starts
  double max_tilt = 5.0;  ///< [deg] a larger measured tilt is refused (wrong frame, wrong IMU)
  double max_acc_bias = 1.5;  ///< [m/s²] a fit needing a larger bias is refused (wrong frame, wrong IMU)

  template <class V>
  void visitFields(V& v) {
    v("window", window, "[s] half-length T of the second-difference windows (each spans 2T)", Constraint::positive());
    v("stride", stride, "[s] time between window starts", Constraint::positive());
    v("max_tilt", max_tilt, "[deg] a larger measured tilt of the reference frame is refused as a frame mismatch",
      Constraint::positive());
    v("max_acc_bias", max_acc_bias,
      "[m/s^2] a fit needing a larger accelerometer bias is refused (the IMU is not the ground truth's)",
      Constraint::positive());
  }
};

/// The measured gravity of the ground truth's world frame.
struct ReferenceGravity {
  Eigen::Vector3d gravity = Eigen::Vector3d(0, 0, -9.81);  ///< g in the ground-truth world [m/s²]
  Eigen::Vector3d acc_bias = Eigen::Vector3d::Zero();      ///< b_a fitted with it [m/s²]
  double tilt_deg = 0.0;        ///< angle between g and −z [deg]
  double tilt_sigma_deg = 0.0;  ///< its 1σ from the fit's residuals [deg]
  double residual_rms = 0.0;    ///< [m] RMS of the second-difference residuals
  int windows = 0;              ///< second differences used
  /// R_level: rotation of the ground-truth world into a gravity-levelled one (R_level g ∥ −z), the
  /// smallest such rotation, so no turn about the vertical.
  Eigen::Matrix3d R_level = Eigen::Matrix3d::Identity();
};

/// Fits g and b_a (model in the file comment). `gt` must have strictly increasing stamps; only
/// windows the IMU covers without a gap longer than 4 sample periods are used. Errors: options
/// invalid, fewer than 6 usable windows, a rank-deficient fit, a non-finite result, |g| outside
/// [9, 10.6] m/s², a tilt above max_tilt or a bias above max_acc_bias.
Result<ReferenceGravity> estimateReferenceGravity(const Trajectory& gt, const std::vector<ImuSample>& imu,
                                                  const ReferenceGravityOptions& options);

/// Rotates the ground truth's world frame by R_level: p ← R p, R_wb ← R R_wb, v ← R v (biases are
/// body-frame quantities and stay).
void levelGroundTruth(const Eigen::Matrix3d& R_level, io::GroundTruth* gt);

}  // namespace msvio::eval
