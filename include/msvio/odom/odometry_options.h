#pragma once
/// @file Options of the odometry manager (odom/odometry_manager.h), in a header of their own so
/// that configuration code does not pull the manager in.

#include "msvio/core/params.h"

namespace msvio {

/// Options of the odometry manager (config key `estimator.chain_segments`, kept there so that
/// existing configuration files load unchanged).
struct OdometryOptions {
  /// Publish every tracking segment in the first one's frame (thesis 4.4.2): at a
  /// re-initialization a 4-DOF transform (yaw + translation) puts the new segment's pose onto
  /// the IMU dead-reckoned pose from the end of the previous segment (after an IMU gap, which
  /// dead reckoning cannot cross, onto the last published pose). false: each segment in its own
  /// level frame.
  bool chain_segments = true;

  template <class V>
  void visitFields(V& v) {
    v("chain_segments", chain_segments,
      "[bool] re-initialized segments continue the previous segment's frame (4-DOF, dead-reckoned)");
  }
};

}  // namespace msvio
