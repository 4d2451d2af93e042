#include "msvio/imu/propagator.h"

#include <algorithm>

#include "msvio/core/so3.h"
#include "msvio/imu/preintegrator.h"

namespace msvio {

NavState propagateMidpoint(const NavState& x, const ImuSample& s0, const ImuSample& s1, const ImuOptions& options) {
  const double dt = toSec(s1.t_ns - s0.t_ns);
  const Eigen::Vector3d g = options.gravity();
  NavState y = x;
  y.t_ns = s1.t_ns;
  const Eigen::Vector3d a0 = x.q * correctAcc(options.L_a, s0.acc, x.b_a) + g;                      // (3.175)
  const Eigen::Vector3d w_avg = options.L_w * (0.5 * (s0.gyro + s1.gyro) - x.b_w);                // (3.176)
  y.q = (x.q * expQuat(Eigen::Vector3d(w_avg * dt))).normalized();                                 // (3.177)
  const Eigen::Vector3d a1 = y.q * correctAcc(options.L_a, s1.acc, x.b_a) + g;                      // (3.178)
  const Eigen::Vector3d a_avg = 0.5 * (a0 + a1);                                                    // (3.179)
  y.p = x.p + x.v * dt + 0.5 * a_avg * dt * dt;                                                     // (3.180)
  y.v = x.v + a_avg * dt;                                                                           // (3.181)
  return y;
}

Status ImuPropagator::addSample(const ImuSample& s) {
  if (!buffer_.empty() && s.t_ns < buffer_.back().t_ns) {
    return Status::Errorf("ImuPropagator::addSample: sample at {} ns is older than the previous one ({} ns)",
                          s.t_ns, buffer_.back().t_ns);
  }
  buffer_.push_back(s);
  while (static_cast<int>(buffer_.size()) > options_.propagator_buffer_size) buffer_.pop_front();
  if (has_state_ && s.t_ns > latest_.t_ns) {
    latest_ = propagateMidpoint(latest_, last_used_, s, options_);
    last_used_ = s;
  }
  return Status::Ok();
}

Status ImuPropagator::setState(const NavState& state) {
  latest_ = state;
  has_state_ = true;
  auto by_time = [](const ImuSample& s, Timestamp t) { return s.t_ns < t; };
  auto it = std::lower_bound(buffer_.begin(), buffer_.end(), state.t_ns, by_time);
  if (it == buffer_.end()) {
    // No sample at or after the state yet: wait for the next one, using the last known as start.
    if (buffer_.empty()) {
      last_used_ = ImuSample{state.t_ns, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
      return Status::Errorf("ImuPropagator::setState: no IMU sample buffered at {} ns", state.t_ns);
    }
    last_used_ = buffer_.back();
    last_used_.t_ns = state.t_ns;  // hold the last reading
    return Status::Ok();
  }
  Status status = Status::Ok();
  if (it->t_ns == state.t_ns) {
    last_used_ = *it;
  } else if (it == buffer_.begin()) {
    // The buffer does not reach back to the state: hold the first reading over the gap.
    last_used_ = *it;
    last_used_.t_ns = state.t_ns;
    status = Status::Errorf("ImuPropagator::setState: buffer starts at {} ns, after the state at {} ns",
                            it->t_ns, state.t_ns);
  } else {
    last_used_ = interpolateImuSample(*(it - 1), *it, state.t_ns);
  }
  for (; it != buffer_.end(); ++it) {
    if (it->t_ns <= latest_.t_ns) continue;
    latest_ = propagateMidpoint(latest_, last_used_, *it, options_);
    last_used_ = *it;
  }
  // Samples older than the newest result are no longer needed (results arrive in time order),
  // but keep the one bracketing it for interpolation.
  while (buffer_.size() > 2 && buffer_[1].t_ns <= state.t_ns) buffer_.pop_front();
  return status;
}

}  // namespace msvio
