// Estimator: what it publishes — segment chaining (4.4.2), the IMU → body conversion and the
// keyframe outputs with their covariance (4.1). The stages and threads: estimator.cpp.
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "msvio/core/so3.h"
#include "msvio/pipeline/estimator.h"

namespace msvio {

NavState Estimator::chained(const NavState& x) const {
  NavState out = x;
  if (chained_) {
    out.q = (T_chain_.q * x.q).normalized();
    out.p = T_chain_ * x.p;
    out.v = T_chain_.q * x.v;
  }
  return out;
}

Eigen::Vector3d Estimator::angularRate(Timestamp t_ns, const Eigen::Vector3d& b_w) const {
  if (imu_.empty()) return Eigen::Vector3d::Zero();
  auto it = std::lower_bound(imu_.begin(), imu_.end(), t_ns,
                             [](const ImuSample& s, Timestamp t) { return s.t_ns < t; });
  Eigen::Vector3d gyro;
  if (it == imu_.end()) {
    gyro = imu_.back().gyro;
  } else if (it == imu_.begin() || it->t_ns == t_ns) {
    gyro = it->gyro;
  } else {
    const ImuSample& a = *(it - 1);
    const double f = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(it->t_ns - a.t_ns);
    gyro = (1.0 - f) * a.gyro + f * it->gyro;
  }
  return correctGyro(options_.imu.L_w, gyro, b_w);
}

OdometryOutput Estimator::toOutput(const NavState& xc, const Eigen::Vector3d& omega_i) const {
  OdometryOutput out;
  out.t_ns = xc.t_ns;
  out.state = to_body_.apply(xc, omega_i);
  out.status = status_;
  out.segment = static_cast<int>(segments_.size()) - 1;
  return out;
}

void Estimator::chainNewSegment(const NavState& est) {
  // Thesis 4.4.2: align position and yaw of the new segment's frame with the odometry that came
  // before it; roll and pitch are observable and stay the new segment's own.
  T_chain_ = Pose();
  chained_ = false;
  if (!options_.chain_segments || segments_.size() < 2) {
    coast_.reset();
    return;
  }
  Pose anchor, current;
  std::string how;
  if (coast_ && coast_->hasState() && propagator_.hasState() && coast_->latest().t_ns == propagator_.latest().t_ns) {
    anchor = coast_chain_ * Pose(coast_->latest().q, coast_->latest().p);
    current = Pose(propagator_.latest().q, propagator_.latest().p);
    how = fmt::format("the IMU dead-reckoned pose ({:.2f} s since the last keyframe)",
                      toSec(coast_->latest().t_ns - segments_[segments_.size() - 2].t_end_ns));
  } else if (last_output_) {
    anchor = *last_output_;
    current = Pose(est.q, est.p);
    how = "the last published pose (no dead reckoning across the gap)";
  } else {
    coast_.reset();
    return;
  }
  coast_.reset();
  const Eigen::Matrix3d R_a = rotZ(yawOf(anchor.q.toRotationMatrix()));
  const Eigen::Matrix3d R_c = rotZ(yawOf(current.q.toRotationMatrix()));
  const Eigen::Matrix3d R = R_a * R_c.transpose();
  T_chain_ = Pose(Eigen::Quaterniond(R), anchor.p - R * current.p);
  chained_ = true;
  emit(est.t_ns, fmt::format("segment {} continues the previous frame: aligned to {} (yaw {:.1f} deg)",
                             segments_.size() - 1, how, yawOf(R) * 180.0 / M_PI));
}

void Estimator::publish(const NavState& est) {
  Eigen::MatrixXd cov;
  if (auto c = window_->latestCovariance(); c.ok()) cov = std::move(*c);
  std::lock_guard<std::recursive_mutex> lk(mu_);
  const NavState xc = chained(est);
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  if (!to_body_.identity()) w = angularRate(est.t_ns, est.b_w);
  OdometryOutput out = toOutput(xc, w);
  if (chained_ && cov.rows() >= 9) {
    // [δp, δθ, δv, ...]: the world-frame blocks δp and δv rotate with the frame; δθ is body-frame.
    Eigen::MatrixXd J = Eigen::MatrixXd::Identity(cov.rows(), cov.cols());
    const Eigen::Matrix3d R = T_chain_.q.toRotationMatrix();
    J.block<3, 3>(0, 0) = R;
    J.block<3, 3>(6, 6) = R;
    cov = J * cov * J.transpose();
  }
  out.covariance = to_body_.covariance(cov, xc, w);
  latest_b_w_ = est.b_w;
  last_output_ = Pose(xc.q, xc.p);
  segments_.back().t_end_ns = est.t_ns;
  ++segments_.back().keyframes;
  if (on_keyframe_) on_keyframe_(out);
}

}  // namespace msvio
