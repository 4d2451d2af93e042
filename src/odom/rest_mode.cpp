// The range-less rest mode of the odometry manager (odom/odometry_manager.h, enableRestMode;
// docs/aux.md, "Rest without a rangefinder"). Not in the thesis: its rest state (4.4.1, Table 4.1)
// needs the rangefinder. States (the machine's enum, so that odometry.csv reads the same):
//   rest      — the IMU is still (aux/stillness.h): a held pose, source aux: position and yaw held,
//               roll and pitch the primary's while it tracks (continuous at the hand-over) else
//               gravity from the rest's mean accelerometer, velocity zero;
//   nominal   — moving, the primary tracks (or coasts after a failure): the primary, 4-DOF aligned
//               at the switch (4.4.2);
//   non-ideal — moving, no primary yet: IMU dead reckoning from the held pose (source aux), at most
//               max_dead_reckoning_s.
#include <fmt/format.h>

#include <cmath>

#include "msvio/core/so3.h"
#include "msvio/odom/odometry_manager.h"

namespace msvio {
namespace {

/// A gap in the final stream longer than this (no source had a state) is not bridged by
/// extrapolating the last row [s].
constexpr double kMaxRowGapS = 0.1;

/// q with its yaw replaced by `yaw` (ZYX: R = R_z(ψ) R_y(θ) R_x(φ)).
Eigen::Quaterniond withYaw(const Eigen::Quaterniond& q, double yaw) {
  const Eigen::Matrix3d R = q.toRotationMatrix();
  return Eigen::Quaterniond(rotZ(yaw) * rotZ(-yawOf(R)) * R).normalized();
}

}  // namespace

void OdometryManager::enableRestMode(const RestModeOptions& options, const AuxOptions& reported) {
  rest_ = std::make_unique<RestMode>(
      options, reported,
      StillnessDetector(options.stillness, imu_.acc_noise_density, imu_.gyro_noise_density, imu_.gravity_magnitude));
  rest_->still.beginRest();  // the vehicle starts still (Table 4.1 starts at rest)
}

bool OdometryManager::restWorldStill() const {
  const RestMode& r = *rest_;
  if (r.a_world.size() < 2) return false;
  const double span = toSec(r.a_world.back().first - r.a_world.front().first);
  if (span < r.options.stillness.window_s * (1.0 - 1e-6) - 1e-3) return false;
  // Each half of the window on its own: the whole window's mean is the velocity change over it,
  // ~0 for a window across a sway's deceleration; a half's mean (white noise: σ/√(T/2) per axis)
  // is the stillness test's reference bound k σ √(2/T).
  const size_t h = r.a_world.size() / 2;
  Eigen::Vector3d old_sum = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < h; ++k) old_sum += r.a_world[k].second;
  const Eigen::Vector3d a_old = old_sum / static_cast<double>(h);
  const Eigen::Vector3d a_new = (r.a_world_sum - old_sum) / static_cast<double>(r.a_world.size() - h);
  return std::max(a_old.norm(), a_new.norm()) < r.still.accBound();
}

void OdometryManager::publishRest(const ImuSample& s, bool propagated, EstimatorStatus status) {
  RestMode& r = *rest_;
  r.still.add(s);
  if (r.dead_reckoning) (void)r.dead_reckoning->addSample(s);
  const bool tracking = propagated && status == EstimatorStatus::kTracking && propagator_.hasState();
  const std::optional<NavState> xp = primaryNow(tracking);
  const StillnessTest st = r.still.test();
  const bool first = !r.has_sample;
  r.has_sample = true;
  const double dt = first ? 0.0 : toSec(s.t_ns - last_final_.t_ns);
  // The last row is the previous sample's (no gap in the stream): what a hold or a dead
  // reckoning may start from, and what a switch is extrapolated from.
  const bool recent = published_ && dt <= kMaxRowGapS;

  // Transitions.
  if (r.state == OdometryState::kRest && !st.still) {
    r.still.endRest();
    r.state = xp ? OdometryState::kNominal : OdometryState::kNonIdeal;
    if (emit_) {
      emit_(s.t_ns, fmt::format("odometry state rest -> {}: moving ({}) after {:.2f} s at rest", toString(r.state),
                                st.why, toSec(s.t_ns - r.t_rest_ns)));
    }
    r.dead_reckoning.reset();
    if (!xp && recent) {
      // Dead reckoning from the held pose carried over the interval (zero velocity), with the
      // rest's biases: the gyro's mean, and the accelerometer's along gravity (|mean â| − g).
      NavState x0 = last_final_;
      x0.t_ns = s.t_ns;
      x0.q = (last_final_.q * expQuat(Eigen::Vector3d(last_final_w_ * dt))).normalized();
      x0.v.setZero();
      x0.b_w = r.still.referenceGyro();
      const Eigen::Vector3d a_ref = r.still.referenceAcc();
      x0.b_a = a_ref.normalized() * (a_ref.norm() - imu_.gravity_magnitude);
      r.dead_reckoning.emplace(imu_);
      (void)r.dead_reckoning->addSample(s);
      (void)r.dead_reckoning->setState(x0);
      r.t_dr_ns = s.t_ns;
    }
  } else if (r.state != OdometryState::kRest && st.still && published_ && recent &&
             last_final_.v.norm() < r.options.max_speed_m_s && restWorldStill()) {
    const OdometryState from = r.state;
    r.state = OdometryState::kRest;
    r.still.beginRest();
    r.dead_reckoning.reset();
    // Hold the last row carried over the interval: no step.
    r.p_hold = last_final_.p + last_final_.v * dt;
    r.yaw_hold = yawOf((last_final_.q * expQuat(Eigen::Vector3d(last_final_w_ * dt))).toRotationMatrix());
    r.t_rest_ns = s.t_ns;
    if (emit_) {
      emit_(s.t_ns, fmt::format("odometry state {} -> rest: still (speed {:.3f} m/s, acceleration {:.3f} m/s^2)",
                                toString(from), last_final_.v.norm(),
                                (r.a_world_sum / static_cast<double>(r.a_world.size())).norm()));
    }
    r.a_world.clear();
    r.a_world_sum.setZero();
  } else if (r.state == OdometryState::kNonIdeal && xp) {
    r.state = OdometryState::kNominal;
    r.dead_reckoning.reset();
    if (emit_) emit_(s.t_ns, "odometry state non-ideal -> nominal: the primary tracks");
  } else if (r.state == OdometryState::kNominal && !xp) {
    r.state = OdometryState::kNonIdeal;  // the primary lost without dead reckoning: no rows
    if (emit_) emit_(s.t_ns, "odometry state nominal -> non-ideal: no primary state");
  }
  if (first) {
    r.t_first_ns = s.t_ns;
    r.t_rest_ns = s.t_ns;
    r.yaw_hold = 0.0;
    r.p_hold.setZero();
  }

  // The row.
  OdometrySource src = OdometrySource::kAux;
  NavState x;
  x.t_ns = s.t_ns;
  Eigen::Vector3d b_w = Eigen::Vector3d::Zero();
  bool have = true;
  if (r.state == OdometryState::kRest) {
    // Roll and pitch: the primary's while it tracks (a bias-aware estimate, and the one the
    // stream continues with), else gravity from the rest's reference mean of the accelerometer
    // (a still IMU measures −g: the complementary filter of 4.3.4 instead integrated the static
    // clip's 0.078 rad/s gyro bias about a horizontal axis, and tilted by 3.1 deg within 0.9 s);
    // position and yaw held, v = 0.
    Eigen::Quaterniond q;
    if (xp) {
      q = xp->q;
      b_w = xp->b_w;
    } else {
      q = Eigen::Quaterniond(levelRotationFromGravity(-r.still.referenceAcc()));
      b_w = r.still.referenceGyro();
    }
    x.q = withYaw(q, r.yaw_hold);
    x.p = r.p_hold;
    x.v.setZero();
    x.b_w = b_w;
  } else if (xp) {
    src = OdometrySource::kWindow;
    x = *xp;
    x.t_ns = s.t_ns;
  } else if (r.dead_reckoning && r.dead_reckoning->hasState() &&
             toSec(s.t_ns - r.t_dr_ns) <= r.options.max_dead_reckoning_s) {
    x = r.dead_reckoning->latest();
    x.t_ns = s.t_ns;
  } else {
    have = false;
  }
  if (!have) {
    r.dead_reckoning.reset();
    return;
  }
  const int k = static_cast<int>(src);
  if (src == OdometrySource::kWindow && published_ && *published_ != src) {
    T_out_[k] = switchTransform(x, s.t_ns, recent);
  } else if (src == OdometrySource::kWindow && !published_) {
    T_out_[k] = Pose();
  }
  // Auxiliary rows (held, dead-reckoned) are in the output frame already.
  NavState xo = x;
  if (src == OdometrySource::kWindow) {
    xo.q = (T_out_[k].q * x.q).normalized();
    xo.p = T_out_[k] * x.p;
    xo.v = T_out_[k].q * x.v;
  }
  const Eigen::Vector3d w = correctGyro(imu_.L_w, s.gyro, x.b_w);
  if (r.state != OdometryState::kRest) {
    const Eigen::Vector3d a_w =
        xo.q * (s.acc - x.b_a) - imu_.gravity_magnitude * Eigen::Vector3d::UnitZ();
    r.a_world.emplace_back(s.t_ns, a_w);
    r.a_world_sum += a_w;
    const Timestamp span = static_cast<Timestamp>(std::llround(r.options.stillness.window_s * 1e9));
    while (r.a_world.size() > 2 && r.a_world.back().first - r.a_world[1].first >= span) {
      r.a_world_sum -= r.a_world.front().second;
      r.a_world.pop_front();
    }
  }
  if (published_ && *published_ != src) recordSwitch(src, xo, src == OdometrySource::kWindow ? T_out_[k] : Pose(), s.t_ns, recent);
  published_ = src;
  last_final_ = xo;
  last_final_w_ = w;
  if (!on_imu_) return;
  OdometryOutput out = toOutput(xo, to_body_.identity() ? Eigen::Vector3d::Zero() : w, status);
  out.t_ns = s.t_ns;
  out.source = src;
  out.odometry_state = r.state;
  if (r.state == OdometryState::kRest) {
    // [δp, δθ, δv]: the hold's σ for position and velocity, the auxiliary's for roll and
    // pitch (AuxOptions::sigma_roll_pitch_rad), yaw growing with the time since the start.
    Eigen::MatrixXd cov = Eigen::MatrixXd::Zero(9, 9);
    const double sp = r.options.sigma_position_m, sv = r.options.sigma_velocity_m_s;
    const double srp = r.reported.sigma_roll_pitch_rad;
    const double sy2 = r.reported.yaw_random_walk * r.reported.yaw_random_walk * std::max(0.0, toSec(s.t_ns - r.t_first_ns));
    cov.block<3, 3>(0, 0).diagonal().setConstant(sp * sp);
    cov.block<3, 3>(3, 3).diagonal() << srp * srp, srp * srp, srp * srp + sy2;
    cov.block<3, 3>(6, 6).diagonal().setConstant(sv * sv);
    out.covariance = to_body_.covariance(cov, xo, w);
  }
  on_imu_(out);
}

}  // namespace msvio
