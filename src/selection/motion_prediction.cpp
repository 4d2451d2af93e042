#include "msvio/selection/motion_prediction.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "msvio/backend/sliding_window.h"
#include "msvio/core/so3.h"
#include "msvio/io/trajectory_io.h"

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
  Pose align;  // identity: the reference is in the window's frame
  if (align_) {
    const NavState newest = window.latest();
    const std::optional<Pose> ref_now = reference_(newest.t_ns);
    if (!ref_now) return out;
    align = yawPositionAlignment(*ref_now, Pose(newest.q, newest.p));
  }
  for (size_t i = 0; i < times.size(); ++i) {
    if (const std::optional<Pose> T = reference_(times[i])) out[i] = align_ ? align * *T : *T;
  }
  return out;
}

std::optional<Pose> interpolatePose(const Trajectory& trajectory, Timestamp t) {
  if (trajectory.empty() || t < trajectory.front().t_ns || t > trajectory.back().t_ns) return std::nullopt;
  const auto after = std::lower_bound(trajectory.begin(), trajectory.end(), t,
                                      [](const StampedPose& s, Timestamp x) { return s.t_ns < x; });
  if (after->t_ns == t) return after->pose;
  const StampedPose& b = *after;
  const StampedPose& a = *(after - 1);
  const double f = static_cast<double>(t - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  return Pose(a.pose.q.slerp(f, b.pose.q).normalized(), (1.0 - f) * a.pose.p + f * b.pose.p);
}

Pose yawPositionAlignment(const Pose& from, const Pose& to) {
  const Eigen::Matrix3d R = to.R() * from.R().transpose();
  // The rotation about z closest to R (its yaw), as in the 4-DOF alignment of H.4-H.6.
  const double yaw = std::atan2(R(1, 0) - R(0, 1), R(0, 0) + R(1, 1));
  const Eigen::Quaterniond q_z(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  return Pose(q_z, to.p - q_z * from.p);
}

Result<std::shared_ptr<const MotionPredictor>> loadReferenceTrajectory(const std::string& path) {
  auto read = io::readTumTrajectory(path);
  if (!read.ok()) return Status::Errorf("reference trajectory: {}", read.status().message());
  auto trajectory = std::make_shared<Trajectory>(std::move(*read));
  if (trajectory->size() < 2) {
    return Status::Errorf("reference trajectory '{}': {} pose(s), at least 2 are needed to interpolate", path,
                          trajectory->size());
  }
  for (size_t i = 1; i < trajectory->size(); ++i) {
    if (!((*trajectory)[i].t_ns > (*trajectory)[i - 1].t_ns)) {
      return Status::Errorf("reference trajectory '{}': stamps not strictly increasing at pose {} ({} after {})", path,
                            i + 1, io::formatNsAsSeconds((*trajectory)[i].t_ns),
                            io::formatNsAsSeconds((*trajectory)[i - 1].t_ns));
    }
  }
  auto reference = [trajectory](Timestamp t) { return interpolatePose(*trajectory, t); };
  return std::shared_ptr<const MotionPredictor>(std::make_shared<ReferenceTrajectoryPredictor>(reference, true));
}

}  // namespace msvio::selection
