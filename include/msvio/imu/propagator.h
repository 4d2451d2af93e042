#pragma once
/// @file IMU-rate propagation of the latest optimized state (thesis 3.5.3, 3.174-3.181).
///
/// The sliding window runs at keyframe rate; between results the latest motion state is pushed
/// forward with every new IMU sample by midpoint integration:
///   a_k = R(q_k) L_a (â_k − b_a) + g                                   (3.175)
///   ω̄ = L_ω (½(ω̂_k + ω̂_{k+1}) − b_ω),  q_{k+1} = q_k ⊗ Exp(ω̄ Δt)     (3.176)-(3.177)
///   a_{k+1} = R(q_{k+1}) L_a (â_{k+1} − b_a) + g,  ā = ½(a_k + a_{k+1})  (3.178)-(3.179)
///   p_{k+1} = p_k + v_k Δt + ½ ā Δt²,  v_{k+1} = v_k + ā Δt             (3.180)-(3.181)
/// (the exact Exp instead of the thesis's first-order quaternion [1, ½ω̄Δt] of 3.177, and the
/// intrinsics L_a, L_ω, identity by default, applied as in 3.11-3.12).
/// When a new optimization result arrives, every buffered sample after its time stamp is
/// re-propagated from it (the boundary sample is interpolated). The buffer is bounded.

#include <deque>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "msvio/core/measurements.h"
#include "msvio/core/status.h"
#include "msvio/core/time.h"
#include "msvio/imu/imu_options.h"

namespace msvio {

/// Motion state of the body at one instant (3.165).
struct NavState {
  Timestamp t_ns = 0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();                 ///< p_wb [m]
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();       ///< q_wb
  Eigen::Vector3d v = Eigen::Vector3d::Zero();                 ///< v_wb [m/s]
  Eigen::Vector3d b_a = Eigen::Vector3d::Zero();               ///< accelerometer bias [m/s^2]
  Eigen::Vector3d b_w = Eigen::Vector3d::Zero();               ///< gyroscope bias [rad/s]
};

/// One midpoint propagation step (3.174)-(3.181) of `x` from sample s0 to s1 (s0.t = x.t).
NavState propagateMidpoint(const NavState& x, const ImuSample& s0, const ImuSample& s1, const ImuOptions& options);

class ImuPropagator {
 public:
  explicit ImuPropagator(const ImuOptions& options) : options_(options) {}

  /// Appends a sample (time-ordered; an older one is an error) and, once a state is set,
  /// propagates the latest state to it.
  Status addSample(const ImuSample& s);

  /// Sets a new optimized state and re-propagates all buffered samples newer than state.t_ns.
  /// Returns an error (but still propagates, holding the first reading over the gap) if the buffer
  /// does not reach back to state.t_ns.
  Status setState(const NavState& state);

  bool hasState() const { return has_state_; }
  /// Latest propagated state (valid when hasState()).
  const NavState& latest() const { return latest_; }
  size_t bufferSize() const { return buffer_.size(); }

 private:
  ImuOptions options_;
  std::deque<ImuSample> buffer_;
  bool has_state_ = false;
  NavState latest_;
  ImuSample last_used_;  // the sample at latest_.t_ns (possibly interpolated)
};

}  // namespace msvio
