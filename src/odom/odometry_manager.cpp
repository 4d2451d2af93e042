// The odometry manager (odom/odometry_manager.h): segments, segment chaining (4.4.2), dead
// reckoning between segments, IMU-rate and keyframe-rate publishing in the body frame.
#include "msvio/odom/odometry_manager.h"

#include <fmt/format.h>

#include <cmath>
#include <utility>

#include "msvio/core/so3.h"

namespace msvio {

const char* toString(EstimatorStatus s) {
  switch (s) {
    case EstimatorStatus::kWaitingForMotion:
      return "waiting-for-motion";
    case EstimatorStatus::kInitializing:
      return "initializing";
    case EstimatorStatus::kTracking:
      return "tracking";
    case EstimatorStatus::kLost:
      return "lost";
  }
  return "unknown";
}

OdometryManager::OdometryManager(const OdometryOptions& options, const ImuOptions& imu, const Pose& T_bi,
                                 bool imu_is_body)
    : options_(options), imu_(imu), to_body_(T_bi, imu.L_w, imu_is_body), propagator_(imu) {}

bool OdometryManager::propagate(const ImuSample& s) {
  if (coast_) (void)coast_->addSample(s);
  return propagator_.addSample(s).ok();
}

void OdometryManager::publishImuRate(const ImuSample& s, bool propagated, EstimatorStatus status) {
  if (!propagated || !on_imu_ || status != EstimatorStatus::kTracking || !propagator_.hasState()) return;
  const NavState& x = propagator_.latest();
  Eigen::Vector3d w = Eigen::Vector3d::Zero();  // the lever-arm velocity's ω_i, body ≠ IMU only
  if (!to_body_.identity()) w = correctGyro(imu_.L_w, s.gyro, x.b_w);
  OdometryOutput out = toOutput(chained(x), w, status);
  out.t_ns = s.t_ns;
  on_imu_(out);
}

void OdometryManager::beginSegment(const SourceState& first, const std::vector<ImuSample>& imu) {
  TrackingSegment seg;
  seg.index = static_cast<int>(segments_.size());
  seg.t_begin_ns = first.x.t_ns;
  segments_.push_back(seg);
  propagator_ = ImuPropagator(imu_);
  for (const auto& s : imu) {
    if (s.t_ns >= first.x.t_ns) (void)propagator_.addSample(s);
  }
  (void)propagator_.setState(first.x);
  chainNewSegment(first.x);
}

void OdometryManager::continueFrom(const NavState& x) { (void)propagator_.setState(x); }

void OdometryManager::endSegment(Timestamp t_ns, const std::string& why, bool imu_continuous) {
  if (imu_continuous && propagator_.hasState()) {
    // Keep dead-reckoning from the last keyframe, to anchor the next segment (4.4.2). A
    // failure while dead-reckoning (no new segment yet) keeps the older, still valid anchor.
    coast_ = std::move(propagator_);
    coast_chain_ = T_chain_;
  } else if (!imu_continuous) {
    coast_.reset();
  }
  propagator_ = ImuPropagator(imu_);
  if (!segments_.empty() && segments_.back().end_reason.empty()) {
    segments_.back().end_reason = why;
    segments_.back().t_reset_ns = t_ns;
  }
}

NavState OdometryManager::chained(const NavState& x) const {
  NavState out = x;
  if (chained_) {
    out.q = (T_chain_.q * x.q).normalized();
    out.p = T_chain_ * x.p;
    out.v = T_chain_.q * x.v;
  }
  return out;
}

OdometryOutput OdometryManager::toOutput(const NavState& xc, const Eigen::Vector3d& omega_i,
                                         EstimatorStatus status) const {
  OdometryOutput out;
  out.t_ns = xc.t_ns;
  out.state = to_body_.apply(xc, omega_i);
  out.status = status;
  out.segment = currentSegment();
  return out;
}

void OdometryManager::chainNewSegment(const NavState& first) {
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
  if (coast_ && coast_->hasState() && propagator_.hasState() &&
      coast_->latest().t_ns == propagator_.latest().t_ns) {
    anchor = coast_chain_ * Pose(coast_->latest().q, coast_->latest().p);
    current = Pose(propagator_.latest().q, propagator_.latest().p);
    how = fmt::format("the IMU dead-reckoned pose ({:.2f} s since the last keyframe)",
                      toSec(coast_->latest().t_ns - segments_[segments_.size() - 2].t_end_ns));
  } else if (last_output_) {
    anchor = *last_output_;
    current = Pose(first.q, first.p);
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
  if (emit_) {
    emit_(first.t_ns, fmt::format("segment {} continues the previous frame: aligned to {} (yaw {:.1f} deg)",
                                  segments_.size() - 1, how, yawOf(R) * 180.0 / M_PI));
  }
}

void OdometryManager::publishKeyframe(SourceState kf, EstimatorStatus status) {
  Eigen::MatrixXd cov = std::move(kf.covariance);
  const NavState xc = chained(kf.x);
  const Eigen::Vector3d& w = kf.omega_i;
  OdometryOutput out = toOutput(xc, w, status);
  if (chained_ && cov.rows() >= 9) {
    // [δp, δθ, δv, ...]: the world-frame blocks δp and δv rotate with the frame; δθ is body-frame.
    Eigen::MatrixXd J = Eigen::MatrixXd::Identity(cov.rows(), cov.cols());
    const Eigen::Matrix3d R = T_chain_.q.toRotationMatrix();
    J.block<3, 3>(0, 0) = R;
    J.block<3, 3>(6, 6) = R;
    cov = J * cov * J.transpose();
  }
  out.covariance = to_body_.covariance(cov, xc, w);
  out.calibration = std::move(kf.calibration);
  last_output_ = Pose(xc.q, xc.p);
  segments_.back().t_end_ns = kf.x.t_ns;
  ++segments_.back().keyframes;
  if (on_keyframe_) on_keyframe_(out);
}

}  // namespace msvio
