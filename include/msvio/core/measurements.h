#pragma once
/// @file Plain measurement packets exchanged between stages (no OpenCV here; image packets
/// live in sensors/). All time stamps are int64 nanoseconds.

#include <Eigen/Core>

#include "msvio/core/time.h"

namespace msvio {

/// One IMU sample in the IMU frame.
struct ImuSample {
  Timestamp t_ns = 0;
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();  ///< angular velocity [rad/s]
  Eigen::Vector3d acc = Eigen::Vector3d::Zero();   ///< specific force [m/s^2]
};

/// One rangefinder reading along the sensor's z axis.
struct RangeSample {
  Timestamp t_ns = 0;
  double range_m = 0.0;  ///< distance [m]; <= 0 means no return
};

}  // namespace msvio
