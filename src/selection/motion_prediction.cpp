#include "msvio/selection/motion_prediction.h"

#include "msvio/backend/sliding_window.h"
#include "msvio/core/so3.h"

namespace msvio::selection {

Eigen::Vector3d constantBodyRate(const NavState& older, const NavState& newer) {
  const double dt = toSec(newer.t_ns - older.t_ns);
  if (!(dt > 0.0)) return Eigen::Vector3d::Zero();
  return logQuat(Eigen::Quaterniond(older.q.conjugate() * newer.q)) / dt;
}

std::vector<Pose> extrapolateConstantVelocity(const NavState& newest, const Eigen::Vector3d& omega_b,
                                              const std::vector<Timestamp>& times) {
  std::vector<Pose> out;
  out.reserve(times.size());
  // The upcoming window's poses {R_k, p_k} of 6.1.3 when no planner reference is given: the newest
  // state continued at constant velocity and body rate, p_k = p + v τ, R_k = R Exp(ω_b τ) (A.2.1).
  for (const Timestamp t : times) {
    const double tau = toSec(t - newest.t_ns);
    const Eigen::Vector3d phi = omega_b * tau;
    out.emplace_back((newest.q * expQuat(phi)).normalized(), newest.p + newest.v * tau);
  }
  return out;
}

namespace {

std::vector<Pose> constantVelocity(const SlidingWindow& window, const std::vector<Timestamp>& times) {
  const NavState newest = window.latest();
  const Eigen::Vector3d w = window.size() >= 2 ? constantBodyRate(window.state(window.size() - 2), newest)
                                               : Eigen::Vector3d::Zero();
  return extrapolateConstantVelocity(newest, w, times);
}

}  // namespace

std::vector<Pose> ConstantVelocityPredictor::predict(const SlidingWindow& window,
                                                     const std::vector<Timestamp>& times) const {
  return constantVelocity(window, times);
}

std::vector<Pose> ReferenceTrajectoryPredictor::predict(const SlidingWindow& window,
                                                        const std::vector<Timestamp>& times) const {
  std::vector<Pose> out = constantVelocity(window, times);
  for (size_t i = 0; i < times.size(); ++i) {
    if (const std::optional<Pose> T = reference_(times[i])) out[i] = *T;
  }
  return out;
}

}  // namespace msvio::selection
