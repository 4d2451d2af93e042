#pragma once
/// @file Online calibration options: camera–IMU (thesis App. E; factors/calibrated_reprojection_factor.h)
/// and IMU intrinsics (App. B.3; factors/imu_factor.h, factors/imu_intrinsics_prior.h).

#include <array>

#include "msvio/core/params.h"
#include "msvio/core/status.h"
#include "msvio/sensors/imu_intrinsics.h"  // ImuIntrinsicsEstimation

namespace msvio {

/// Which calibration parameters the window estimates, and the prior that ties them to the rig's
/// (or the previous run's) values in the first window. The prior enters the first window like the
/// gauge prior and is then carried by the marginalization prior; without it a start with little
/// excitation could move the extrinsic freely (App. E assumes excitation).
struct OnlineCalibrationOptions {
  bool estimate_extrinsics = false;   ///< camera–IMU rotation and translation (E.1)
  bool estimate_time_offset = false;  ///< camera–IMU time offset d, t_imu = t_cam + d (E.2)
  double prior_rotation_rad = 0.035;  ///< σ of the extrinsic rotation prior [rad] (≈ 2°)
  double prior_translation_m = 0.03;  ///< σ of the extrinsic translation prior [m]
  double prior_time_offset_s = 0.02;  ///< σ of the time-offset prior [s]
  /// An estimate farther than this from the prior's centre is a divergence: the window fails
  /// (and the estimator resets, keeping the last good calibration) [s].
  double max_time_offset_change_s = 0.1;
  /// The IMU intrinsics (B.3): none, the accelerometer's scale, or all of L_a and L_ω.
  ImuIntrinsicsEstimation imu_intrinsics = ImuIntrinsicsEstimation::kNone;
  /// σ of the accelerometer scale prior [-] (2 %): of s (acc_scale), of L_a's diagonal (full).
  double prior_acc_scale = 0.02;
  double prior_acc_misalignment = 0.0175;   ///< σ of L_a's off-diagonal entries (full) [-] (≈ 1°)
  double prior_gyro_scale = 0.02;           ///< σ of L_ω's diagonal (full) [-] (2 %)
  double prior_gyro_misalignment = 0.0175;  ///< σ of L_ω's off-diagonal entries (full) [-] (≈ 1°)

  template <class V>
  void visitFields(V& v) {
    v("estimate_extrinsics", estimate_extrinsics, "[bool] estimate each camera's extrinsic T_ic online (App. E.1)");
    v("estimate_time_offset", estimate_time_offset,
      "[bool] estimate each camera's time offset online (App. E.2; needs the anchored_bearing landmark model)");
    v("prior_rotation_rad", prior_rotation_rad, "[rad] prior std of the extrinsic rotation", Constraint::positive());
    v("prior_translation_m", prior_translation_m, "[m] prior std of the extrinsic translation",
      Constraint::positive());
    v("prior_time_offset_s", prior_time_offset_s, "[s] prior std of the time offset", Constraint::positive());
    v("max_time_offset_change_s", max_time_offset_change_s,
      "[s] a time-offset estimate this far from its prior is a divergence", Constraint::positive());
    v("imu_intrinsics", imu_intrinsics,
      "IMU intrinsics estimated online (App. B.3): none, acc_scale (the diagonal of L_a, as a scale of "
      "imu.L_a) or full (all of L_a and L_w, as corrections of imu.L_a, imu.L_w)");
    v("prior_acc_scale", prior_acc_scale,
      "[-] prior std of the accelerometer scale correction (acc_scale) or of L_a's diagonal (full)",
      Constraint::positive());
    v("prior_acc_misalignment", prior_acc_misalignment,
      "[-] prior std of L_a's off-diagonal entries (imu_intrinsics: full)", Constraint::positive());
    v("prior_gyro_scale", prior_gyro_scale, "[-] prior std of L_w's diagonal (imu_intrinsics: full)",
      Constraint::positive());
    v("prior_gyro_misalignment", prior_gyro_misalignment,
      "[-] prior std of L_w's off-diagonal entries (imu_intrinsics: full)", Constraint::positive());
  }
  bool estimatesAccScale() const { return imu_intrinsics == ImuIntrinsicsEstimation::kAccScale; }
  bool estimatesFullIntrinsics() const { return imu_intrinsics == ImuIntrinsicsEstimation::kFull; }
  bool any() const {
    return estimate_extrinsics || estimate_time_offset || imu_intrinsics != ImuIntrinsicsEstimation::kNone;
  }
};

}  // namespace msvio
