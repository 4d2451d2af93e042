#pragma once
/// @file Virtual body-frame IMU from an IMU mounted at an offset (thesis 3.2.4, 3.80-3.81).
///
///   â_b = R_bi [â_i + ω̇_i × p_ib + ω̂_i × (ω̂_i × p_ib)],  p_ib = −R_bi^T p_bi   (3.80)
///   ω̂_b = R_bi ω̂_i                                                            (3.81)
/// ω̇_i comes from numerical differentiation of the gyroscope (central differences), which
/// amplifies noise: with a large lever arm, raise the accelerometer noise and random-walk
/// densities accordingly (thesis 3.2.4). Non-isotropic noise would need rotating by R_bi.

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "msvio/core/measurements.h"
#include "msvio/core/pose.h"

namespace msvio {

/// (3.80)-(3.81) for one sample, given the angular acceleration ω̇_i [rad/s^2] in the IMU frame.
ImuSample virtualBodySample(const ImuSample& s_i, const Eigen::Vector3d& omega_dot_i, const Pose& T_bi);

/// Streaming converter: push IMU-frame samples, get body-frame samples one sample later
/// (ω̇ by central differences; forward/backward differences at the first sample).
class VirtualImu {
 public:
  explicit VirtualImu(const Pose& T_bi) : T_bi_(T_bi) {}

  /// Returns the body-frame sample of the previous push (none after the first push).
  std::optional<ImuSample> push(const ImuSample& s_i);

  /// Converts a whole time-sorted sequence at once (same result as streaming plus a final
  /// backward-difference sample for the last element).
  static std::vector<ImuSample> convert(const std::vector<ImuSample>& samples_i, const Pose& T_bi);

 private:
  Pose T_bi_;
  std::optional<ImuSample> prev_;  // sample k−1
  std::optional<ImuSample> curr_;  // sample k, waiting for k+1
};

}  // namespace msvio
