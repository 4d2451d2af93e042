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
  if (aux_) aux_->addImu(s);
  if (coast_) (void)coast_->addSample(s);
  return propagator_.addSample(s).ok();
}

void OdometryManager::publishImuRate(const ImuSample& s, bool propagated, EstimatorStatus status) {
  if (aux_) {
    publishFinal(s, propagated, status);
    return;
  }
  if (rest_) {
    publishRest(s, propagated, status);
    return;
  }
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
  primary_failed_ = true;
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
  T_chain_ = fourDofChange(anchor, current);
  chained_ = true;
  if (emit_) {
    emit_(first.t_ns, fmt::format("segment {} continues the previous frame: aligned to {} (yaw {:.1f} deg)",
                                  segments_.size() - 1, how, yawOf(T_chain_.R()) * 180.0 / M_PI));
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

// --- The auxiliary estimator, the state machine and the final stream (4.3-4.4). ---

namespace {


/// x mapped by T (the 4-DOF frame change of a source): pose and velocity.
NavState transformed(const Pose& T, const NavState& x) {
  NavState out = x;
  out.q = (T.q * x.q).normalized();
  out.p = T * x.p;
  out.v = T.q * x.v;
  return out;
}


double rollOf(const Eigen::Matrix3d& R) { return std::atan2(R(2, 1), R(2, 2)); }
double pitchOf(const Eigen::Matrix3d& R) { return -std::asin(std::max(-1.0, std::min(1.0, R(2, 0)))); }

SourceAgreement agreement(const NavState& p, const NavState& a) {
  const Eigen::Matrix3d Rp = p.q.toRotationMatrix(), Ra = a.q.toRotationMatrix();
  SourceAgreement g;
  g.velocity_diff_m_s = (Rp.transpose() * p.v - Ra.transpose() * a.v).norm();
  g.roll_diff_rad = std::abs(wrapAngle(rollOf(Rp) - rollOf(Ra)));
  g.pitch_diff_rad = std::abs(pitchOf(Rp) - pitchOf(Ra));
  return g;
}

}  // namespace

void OdometryManager::enableAux(const AuxiliaryOdometryOptions& options, const AuxSensors& sensors) {
  aux_options_ = options;
  aux_ = std::make_unique<AuxEstimator>(options.estimator, sensors);
  aux_rangefinder_ = sensors.rangefinder;
  aux_->setEventSink([this](Timestamp t, const std::string& e) {
    if (emit_) emit_(t, e);
  });
  fsm_.emplace(options.fsm);
  fsm_->setEventSink([this](Timestamp t, const std::string& e) {
    if (emit_) emit_(t, e);
  });
}

void OdometryManager::addRange(const RangeSample& s) {
  if (!aux_) return;
  if (s.range_m > 0.0) last_range_m_ = s.range_m;
  aux_->addRange(s);
}

void OdometryManager::addDownwardFeatures(const FeatureFrame& f, Timestamp t_ns) {
  if (aux_) aux_->addFeatures(f, t_ns);
}

std::optional<std::string> OdometryManager::takePrimaryRestart() {
  std::optional<std::string> out = std::move(primary_restart_);
  primary_restart_.reset();
  return out;
}

std::optional<OdometryState> OdometryManager::odometryState() const {
  if (rest_) return rest_->state;
  if (!fsm_) return std::nullopt;
  return fsm_->state();
}

std::optional<NavState> OdometryManager::primaryNow(bool tracking) const {
  if (tracking) return chained(propagator_.latest());
  if (coast_ && coast_->hasState()) return transformed(coast_chain_, coast_->latest());
  return std::nullopt;
}

Pose OdometryManager::switchTransform(const NavState& x, Timestamp t_ns, bool extrapolate) const {
  // Smooth switch (4.4.2): the new source's position and yaw are put onto the output's own
  // motion — the last row carried over the sample interval (p + v Δt, q ⊗ Exp(ω Δt)) — so the
  // switch adds no step (the old source's correction in this one interval, if any, is not
  // published); velocity turns with the transform's yaw.
  const double dt = extrapolate ? toSec(t_ns - last_final_.t_ns) : 0.0;
  NavState anchor = last_final_;
  anchor.p = last_final_.p + last_final_.v * dt;
  anchor.q = (last_final_.q * expQuat(Eigen::Vector3d(last_final_w_ * dt))).normalized();
  return fourDofChange(Pose(anchor.q, anchor.p), Pose(x.q, x.p));
}

void OdometryManager::recordSwitch(OdometrySource src, const NavState& xo, const Pose& T, Timestamp t_ns,
                                   bool extrapolate) {
  const double dt = extrapolate ? toSec(t_ns - last_final_.t_ns) : 0.0;
  const Eigen::Vector3d p_pred = last_final_.p + last_final_.v * dt;
  const Eigen::Quaterniond q_pred = last_final_.q * expQuat(Eigen::Vector3d(last_final_w_ * dt));
  const double dp = (xo.p - p_pred).norm();
  const double dyaw = std::abs(headingOf((xo.q * q_pred.conjugate()).toRotationMatrix()));
  ++switch_stats_.switches;
  switch_stats_.max_position_step_m = std::max(switch_stats_.max_position_step_m, dp);
  switch_stats_.max_yaw_step_rad = std::max(switch_stats_.max_yaw_step_rad, dyaw);
  if (emit_) {
    emit_(t_ns, fmt::format("odometry source {} -> {}: aligned (4-DOF, yaw {:.2f} deg); step {:.3f} mm, "
                            "yaw {:.4f} deg against the extrapolated previous row",
                            enumName(*published_), enumName(src), yawOf(T.q.toRotationMatrix()) * 180.0 / M_PI,
                            dp * 1e3, dyaw * 180.0 / M_PI));
  }
}

void OdometryManager::publishFinal(const ImuSample& s, bool propagated, EstimatorStatus status) {
  const bool tracking = propagated && status == EstimatorStatus::kTracking && propagator_.hasState();
  std::optional<NavState> xp = primaryNow(tracking);
  std::optional<AuxState> xa = aux_->state();
  // The state machine (4.4.1) and its actions (Table 4.1).
  FsmInput in;
  in.t_ns = s.t_ns;
  in.range_m = last_range_m_;
  // Without a rangefinder (the depth-aided velocity, 7.5): the auxiliary altitude above its first
  // start plus the range a rangefinder would read on the ground (OdometryFsmOptions).
  if (!aux_rangefinder_) {
    in.range_m =
        xa ? std::optional<double>(xa->x.p.z() + aux_options_.fsm.rangeless_ground_range_m) : std::nullopt;
  }
  in.gyro_norm_rad_s = s.gyro.norm();
  in.aux_running = aux_->ready();
  in.primary_tracking = tracking;
  in.primary_failed = primary_failed_;
  primary_failed_ = false;
  if (tracking && xa) in.agreement = agreement(*xp, xa->x);
  const FsmActions a = fsm_->step(in);
  if (a.restart_primary) {
    primary_restart_ = fsm_->state() == OdometryState::kRest
                           ? "the odometry state machine stops the primary at rest"
                           : "the odometry state machine re-initializes the primary (not safe in time)";
  }
  // Standby (AuxiliaryOdometryOptions::standby): the UKF keeps running while nominal, and a
  // failure (pre-nonideal) continues it rather than restarting it from the primary's velocity,
  // which is then dead reckoning since the last keyframe (Table 4.1 stops and restarts it).
  const bool standby = aux_options_.standby;
  if (a.stop_aux && !standby) aux_->stop();
  const bool warm = standby && fsm_->state() == OdometryState::kPreNonIdeal && aux_->initialized();
  if (a.start_aux && !warm) {
    // In the air: the UKF starts from the primary's velocity in the navigation frame.
    Eigen::Vector3d v_n0 = Eigen::Vector3d::Zero();
    if (xp) v_n0 = rotZ(-yawOf(xp->q.toRotationMatrix())) * xp->v;
    aux_->restart(v_n0);
  }
  aux_->setClamped(fsm_->auxClamped());
  if (a.stop_aux || a.start_aux) xa = aux_->state();

  // The row: the active source, or the other one while the active one has no state.
  OdometrySource src = fsm_->activeSource();
  if (src == OdometrySource::kAux && !xa && xp) src = OdometrySource::kWindow;
  if (src == OdometrySource::kWindow && !xp && xa) src = OdometrySource::kAux;
  std::optional<NavState> x = src == OdometrySource::kAux ? (xa ? std::optional<NavState>(xa->x) : std::nullopt) : xp;
  if (!x) return;
  x->t_ns = s.t_ns;
  const int k = static_cast<int>(src);
  if (published_ && *published_ != src) {
    T_out_[k] = switchTransform(*x, s.t_ns);
  } else if (!published_) {
    T_out_[k] = Pose();
  }
  const NavState xo = transformed(T_out_[k], *x);
  const Eigen::Vector3d w = correctGyro(imu_.L_w, s.gyro, x->b_w);
  if (published_ && *published_ != src) recordSwitch(src, xo, T_out_[k], s.t_ns);
  published_ = src;
  last_final_ = xo;
  last_final_w_ = w;
  if (!on_imu_) return;
  OdometryOutput out = toOutput(xo, to_body_.identity() ? Eigen::Vector3d::Zero() : w, status);
  out.t_ns = s.t_ns;
  out.source = src;
  out.odometry_state = fsm_->state();
  if (src == OdometrySource::kAux) {
    // [δp, δθ, δv] of the auxiliary state: δp and δv are world-frame blocks and turn with T.
    Eigen::MatrixXd cov = xa->covariance;
    const Eigen::Matrix3d R = T_out_[k].q.toRotationMatrix();
    Eigen::MatrixXd J = Eigen::MatrixXd::Identity(9, 9);
    J.block<3, 3>(0, 0) = R;
    J.block<3, 3>(6, 6) = R;
    out.covariance = to_body_.covariance(J * cov * J.transpose(), xo, w);
  }
  on_imu_(out);
}

}  // namespace msvio
