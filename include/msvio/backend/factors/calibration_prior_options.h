#pragma once
/// @file Online camera–IMU calibration options (thesis App. E; factors/calibrated_reprojection_factor.h).

#include "msvio/core/params.h"
#include "msvio/core/status.h"

namespace msvio {

/// Which camera–IMU calibration parameters the window estimates, and the prior that ties them to
/// the rig's (or the previous run's) values in the first window. The prior enters the first
/// window like the gauge prior and is then carried by the marginalization prior; without it a
/// start with little excitation could move the extrinsic freely (App. E assumes excitation).
struct OnlineCalibrationOptions {
  bool estimate_extrinsics = false;   ///< camera–IMU rotation and translation (E.1)
  bool estimate_time_offset = false;  ///< camera–IMU time offset d, t_imu = t_cam + d (E.2)
  double prior_rotation_rad = 0.035;  ///< σ of the extrinsic rotation prior [rad] (≈ 2°)
  double prior_translation_m = 0.03;  ///< σ of the extrinsic translation prior [m]
  double prior_time_offset_s = 0.02;  ///< σ of the time-offset prior [s]
  /// An estimate farther than this from the prior's centre is a divergence: the window fails
  /// (and the estimator resets, keeping the last good calibration) [s].
  double max_time_offset_change_s = 0.1;
  /// The accelerometer's scale per axis (B.3, the diagonal of L_a): L_a' = (I + diag(s)) L_a.
  bool estimate_acc_scale = false;
  double prior_acc_scale = 0.02;  ///< σ of the scale prior [-] (2 %)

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
    v("estimate_acc_scale", estimate_acc_scale,
      "[bool] estimate the accelerometer's per-axis scale online (App. B.3, diagonal of L_a)");
    v("prior_acc_scale", prior_acc_scale, "[-] prior std of the accelerometer scale correction",
      Constraint::positive());
  }
  bool any() const { return estimate_extrinsics || estimate_time_offset || estimate_acc_scale; }
};

}  // namespace msvio
