// The auxiliary estimator (aux/aux_estimator.h, thesis 4.3).
#include "msvio/aux/aux_estimator.h"

#include <fmt/format.h>

#include <cmath>

#include "msvio/core/so3.h"

namespace msvio {
namespace {

/// Roll and pitch (Z-Y-X Euler angles) of the level-to-IMU attitude R [rad].
void rollPitchOf(const Eigen::Matrix3d& R, double* roll, double* pitch) {
  *roll = std::atan2(R(2, 1), R(2, 2));
  *pitch = -std::asin(std::max(-1.0, std::min(1.0, R(2, 0))));
}

constexpr int kN = 7;  // [z, v_n, b_a] (4.38)
// IMU samples of the velocity difference that estimates the linear acceleration (0.1 s at 200 Hz:
// the flow corrects the velocity at 20 Hz, so a shorter span sees its steps).
constexpr size_t kAccWindow = 21;

Eigen::Matrix3d levelRotation(double roll, double pitch) {
  return (Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

}  // namespace

AuxEstimator::AuxEstimator(const AuxOptions& options, const AuxSensors& sensors)
    : options_(options),
      sensors_(sensors),
      attitude_(options.attitude, sensors.gravity),
      altitude_(options.altitude, sensors.T_ir, sensors.range_max_m, sensors.range_noise_m),
      ukf_(options.unscented) {}

void AuxEstimator::restart(const Eigen::Vector3d& v_n0) {
  if (!sensors_.rangefinder && ukf_.initialized()) z_keep_ = ukf_.mean()(0) + z_offset_;
  ukf_ = UnscentedKalmanFilter(options_.unscented);
  altitude_.restart();
  v_seed_ = v_n0;
  stopped_ = false;
  prev_frame_.reset();
  recent_v_.clear();
  recent_v3_.clear();
  recent_z_.clear();
  recent_vn_.clear();
  gated_streak_ = 0;
  z_offset_ = 0.0;
  height_held_ = false;
  p_xy_.setZero();
  P_xy_.setZero();
}

void AuxEstimator::stop() {
  restart();
  stopped_ = true;
}

void AuxEstimator::setClamped(bool clamped) {
  if (clamped && !clamped_) yaw_hold_ = outputYaw();
  clamped_ = clamped;
}

void AuxEstimator::start(double z, Timestamp t_ns) {
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(kN);
  x0(0) = z;
  x0.segment<3>(1) = v_seed_;
  Eigen::VectorXd d(kN);
  d << options_.sigma_z0_m, Eigen::Vector3d::Constant(options_.sigma_v0_m_s),
      Eigen::Vector3d::Constant(options_.sigma_ba0_m_s2);
  ukf_.reset(x0, d.cwiseAbs2().asDiagonal());  // (4.39)
  t_start_ns_ = t_ns;
  ++stats_.starts;
  if (emit_) emit_(t_ns, fmt::format("auxiliary estimator started at altitude {:.3f} m", z));
}

void AuxEstimator::addImu(const ImuSample& s) {
  const Timestamp t_prev = t_ns_;
  const Eigen::Vector3d gyro_prev = last_gyro_;
  const bool had = have_gyro_;
  // The linear acceleration for the attitude filter's gravity reference: the UKF velocity's
  // change over the last kAccWindow samples (flow-corrected, so not just the accelerometer
  // turned by the filter's own attitude), in the filter's world frame (its yaw).
  // Only with the flow velocity (a downward camera): without it the UKF's horizontal velocity is
  // the accelerometer turned by this filter's own attitude, and taking that acceleration out of â
  // made a tilt error unobservable (on a flight without a downward camera the tilt drifted until
  // the tilt-corrected altitude was 3-7 cm off, tests/aux/test_aux_uneven_floor.cpp).
  Eigen::Vector3d a_lin_w = Eigen::Vector3d::Zero();
  if (sensors_.T_ic && ukf_.initialized() && recent_vn_.size() >= 2) {
    const double span = toSec(recent_vn_.back().first - recent_vn_.front().first);
    if (span > 0.0)
      a_lin_w = rotZ(attitude_.yaw()) * ((recent_vn_.back().second - recent_vn_.front().second) / span);
  }
  attitude_.add(s, a_lin_w);
  t_ns_ = s.t_ns;
  last_gyro_ = s.gyro;
  last_acc_ = s.acc;
  have_gyro_ = true;
  if (!had) return;
  const double dt = toSec(s.t_ns - t_prev);
  if (!(dt > 0.0)) return;
  // Gyro rotation since the previous downward frame (the flow's de-rotation, 4.3.1).
  const Eigen::Vector3d w_mid = 0.5 * (gyro_prev + s.gyro) - attitude_.gyroBias();
  dq_since_ = (dq_since_ * expQuat(Eigen::Vector3d(w_mid * dt))).normalized();
  if (clamped_) yaw_offset_ = yaw_hold_ - attitude_.yaw();
  still_.emplace_back(s.acc.norm() - sensors_.gravity, (s.gyro - attitude_.gyroBias()).norm());
  while (static_cast<int>(still_.size()) > options_.stationary_window) still_.pop_front();
  // Without a rangefinder (7.5) nothing else starts the filter: it starts here, at the altitude
  // it stopped at (0 at the first start), from the seed velocity.
  if (!sensors_.rangefinder && !ukf_.initialized() && !stopped_ && attitude_.initialized())
    start(z_keep_, s.t_ns);
  if (!ukf_.initialized()) return;
  // UKF prediction (4.40)-(4.42) with the input u = [φ, θ, â, ω_y, ω_z].
  const double roll = attitude_.roll(), pitch = attitude_.pitch();
  const Eigen::Matrix3d Rl = levelRotation(roll, pitch);
  const Eigen::Vector3d a = s.acc;
  const double psi_dot = (s.gyro.y() * std::sin(roll) + s.gyro.z() * std::cos(roll)) / std::cos(pitch);  // (4.41)
  const double g = sensors_.gravity;
  auto f = [&](const Eigen::VectorXd& x, const Eigen::VectorXd& w) {
    Eigen::VectorXd y = x;
    const Eigen::Vector3d v = x.segment<3>(1);
    const Eigen::Vector3d ba = x.segment<3>(4);
    const Eigen::Vector3d acc = Rl * (a - ba - w.head<3>()) - g * Eigen::Vector3d::UnitZ() -
                                psi_dot * Eigen::Vector3d::UnitZ().cross(v);
    y(0) = x(0) + dt * v.z();
    y.segment<3>(1) = v + dt * acc;
    y.segment<3>(4) = ba + dt * w.tail<3>();
    return y;
  };
  Eigen::Matrix<double, 6, 6> Q = Eigen::Matrix<double, 6, 6>::Zero();  // (4.44), as densities
  Q.topLeftCorner<3, 3>().diagonal().setConstant(options_.acc_noise_density * options_.acc_noise_density / dt);
  Q.bottomRightCorner<3, 3>().diagonal().setConstant(options_.acc_bias_random_walk * options_.acc_bias_random_walk /
                                                     dt);
  if (!ukf_.predict(f, Q).ok()) {
    if (emit_) emit_(s.t_ns, "auxiliary estimator: UKF prediction failed; restarting");
    restart();
    return;
  }
  if (clamped_ && options_.zero_velocity_sigma_m_s > 0.0 && still()) {
    {
      const double sz = options_.zero_velocity_sigma_m_s;
      if (ukf_.update([](const Eigen::VectorXd& x) { return Eigen::VectorXd(x.segment<3>(1)); },
                      Eigen::VectorXd::Zero(3), Eigen::MatrixXd::Identity(3, 3) * sz * sz)) {
        ++stats_.zero_velocity_updates;
      }
    }
  }
  recent_vn_.emplace_back(s.t_ns, ukf_.mean().segment<3>(1));
  while (recent_vn_.size() > kAccWindow) recent_vn_.pop_front();
  // The published height at rest: held like x, y and yaw once the filter is ready and still (the range
  // noise moves the altitude's running mean by millimetres, not the vehicle); after the rest
  // the offset to the UKF altitude fades out over height_release_s.
  // Only while still: the state machine leaves rest when the range has risen past its takeoff
  // threshold, so the climb's first centimetres are clamped time too.
  // The first start is on the ground (the state machine starts at rest), where the vehicle cannot
  // descend: the IMU alone decides. The altitude slope, there for a steady descent at a landing,
  // is noise on the ground (12 readings of 1 cm: σ 0.04 m/s, 25: 0.014 m/s, against 0.03 m/s)
  // and let the height follow the filter's convergence by 3.7 mm whenever it failed.
  if (options_.hold_height_at_rest && clamped_ && ready() && still(/*imu_only=*/stats_.starts == 1)) {
    if (!height_held_) z_hold_ = ukf_.mean()(0) + z_offset_;
    height_held_ = true;
  } else if (height_held_) {
    z_offset_ = z_hold_ - ukf_.mean()(0);  // released: continuous, then fading
    height_held_ = false;
  } else if (!clamped_) {
    // (a stillness test failing at rest — the altitude slope of 12 noisy readings — keeps the
    // offset: the height then moves only with the filter, and is held again when still)
    z_offset_ *= options_.height_release_s > 0.0 ? std::exp(-dt / options_.height_release_s) : 0.0;
  }
  // Horizontal position (4.3.4): the UKF velocity rotated into the auxiliary frame.
  if (!clamped_) {
    const Eigen::Matrix2d Rz = rotZ(outputYaw()).topLeftCorner<2, 2>();
    p_xy_ += dt * Rz * ukf_.mean().segment<2>(1);
    P_xy_ += dt * dt * Rz * ukf_.covariance().block<2, 2>(1, 1) * Rz.transpose();
  }
}

bool AuxEstimator::still(bool imu_only) const {
  if (static_cast<int>(still_.size()) < options_.stationary_window) return false;
  if (!sensors_.rangefinder) imu_only = true;  // no altitude readings to take a slope of
  if (!imu_only && recent_z_.size() < 10) return false;
  double acc = 0.0, gyro = 0.0;
  for (const auto& [a_dev, w] : still_) {
    acc += a_dev;
    gyro += w;
  }
  const double n = static_cast<double>(still_.size());
  if (std::abs(acc / n) >= options_.stationary_acc_m_s2 || gyro / n >= options_.stationary_gyro_rad_s) return false;
  if (imu_only) return true;
  // Least-squares slope of the recent altitudes.
  double st = 0.0, sz = 0.0;
  for (const auto& [t, z] : recent_z_) {
    st += toSec(t - recent_z_.front().first);
    sz += z;
  }
  const double m = static_cast<double>(recent_z_.size());
  const double tm = st / m, zm = sz / m;
  double stt = 0.0, stz = 0.0;
  for (const auto& [t, z] : recent_z_) {
    const double dt = toSec(t - recent_z_.front().first) - tm;
    stt += dt * dt;
    stz += dt * (z - zm);
  }
  return stt > 0.0 && std::abs(stz / stt) < options_.stationary_climb_m_s;
}

void AuxEstimator::addRange(const RangeSample& s) {
  if (!attitude_.initialized()) return;
  RangeAltitude::Verdict why;
  // The jump test as an innovation gate on the UKF's altitude where it runs (RangeAltitude::add).
  std::optional<AltitudeObservation> predicted;
  if (ukf_.initialized() && !stopped_) predicted = AltitudeObservation{s.t_ns, ukf_.mean()(0), ukf_.covariance()(0, 0)};
  const double ground_before = altitude_.groundOffset();
  const auto obs = altitude_.add(s, attitude_.roll(), attitude_.pitch(), &why, predicted);
  switch (why) {
    case RangeAltitude::Verdict::kNoReturn:
      ++stats_.range_no_return;
      break;
    case RangeAltitude::Verdict::kOutOfRange:
      ++stats_.range_out_of_range;
      break;
    case RangeAltitude::Verdict::kJump:
      ++stats_.range_jumps;
      break;
    case RangeAltitude::Verdict::kGroundStep:
      ++stats_.ground_steps;
      if (emit_) {
        emit_(s.t_ns, fmt::format("auxiliary estimator: the ground moved by {:.3f} m (range step; {:.3f} m since "
                                  "the start)",
                                  altitude_.groundOffset() - ground_before, altitude_.groundOffset()));
      }
      break;
    case RangeAltitude::Verdict::kAccepted:
      break;
  }
  if (!obs) return;
  ++stats_.range_accepted;
  recent_z_.emplace_back(s.t_ns, obs->z);
  while (!recent_z_.empty() && recent_z_.front().first < s.t_ns - kNsPerSec / 2) recent_z_.pop_front();
  if (stopped_) return;
  if (!ukf_.initialized()) {
    start(obs->z, s.t_ns);
    return;
  }
  const Eigen::VectorXd z = Eigen::VectorXd::Constant(1, obs->z);
  const Eigen::MatrixXd R = Eigen::MatrixXd::Constant(1, 1, obs->var);
  (void)ukf_.update([](const Eigen::VectorXd& x) { return Eigen::VectorXd(x.head<1>()); }, z, R);  // (4.45)
}

void AuxEstimator::addFeatures(const FeatureFrame& frame, Timestamp t_ns) {
  if (!sensors_.T_ic || !attitude_.initialized()) return;
  if (sensors_.depth) {
    depthCorrection(frame, t_ns);
    return;
  }
  const Pose& T_ic = *sensors_.T_ic;
  const Eigen::Quaterniond q_now = attitude_.q_wi();
  // Camera height above the ground now, from the UKF (4.31: the rangefinder's altitude).
  double depth = 0.0, depth_var = 0.0;
  const bool depth_valid = ukf_.initialized();
  if (depth_valid) {
    depth = ukf_.mean()(0) - altitude_.groundOffset() + (q_now * T_ic.p).z();
    depth_var = ukf_.covariance()(0, 0);
  }
  if (prev_frame_ && depth_prev_valid_ && ukf_.initialized()) {
    FlowGeometry g;
    const Eigen::Matrix3d R_ic = T_ic.R();
    g.R_c1c0 = R_ic.transpose() * dq_since_.toRotationMatrix().transpose() * R_ic;
    g.n_c0 = R_ic.transpose() * (q_prev_.conjugate() * Eigen::Vector3d(0, 0, -1));
    g.depth_m = depth_prev_;
    g.depth_var = depth_var_prev_;
    g.dt_s = toSec(t_ns - prev_t_ns_);
    g.T_ic = T_ic;
    g.omega_i = attitude_.rate();
    rollPitchOf(q_prev_.toRotationMatrix(), &g.roll, &g.pitch);
    const FlowVelocityResult r = flowVelocity(*prev_frame_, frame, g, options_.flow);
    if (!r.velocity) {
      if (r.rejected == "too few features") ++stats_.flow_too_few;
      if (r.rejected == "ground not planar") ++stats_.flow_not_planar;
      if (r.rejected == "too low") ++stats_.flow_too_low;
    } else {
      // Observation noise (4.49)-(4.50): running deviation of the last N flow velocities.
      recent_v_.push_back(r.velocity->v_l);
      while (static_cast<int>(recent_v_.size()) > options_.velocity_std_window) recent_v_.pop_front();
      const Eigen::Vector2d s =
          Eigen::Vector2d::Constant(options_.velocity_sigma_base) +
          options_.velocity_sigma_scale *
              flowVelocityDeviation(recent_v_, options_.velocity_std_detrend);  // (4.50)
      Eigen::MatrixXd R = r.velocity->cov;
      R.diagonal() += s.cwiseAbs2();
      const Eigen::VectorXd z = r.velocity->v_l;
      // (4.47) with the flow's timing: two frames give the mean velocity over their interval, i.e.
      // the velocity half an interval before the newer one, v(t1) − ½Δt a (without this the
      // filter lagged by 0.04 m/s while accelerating at 1.7 m/s² at 20 Hz). a: the newest IMU
      // sample's specific force in the level frame (4.40), with the state's bias.
      const double half_dt = 0.5 * g.dt_s;
      const Eigen::Matrix3d Rl = levelRotation(attitude_.roll(), attitude_.pitch());
      const Eigen::Vector3d acc = last_acc_;
      const bool used = gatedVelocityUpdate(
          [&](const Eigen::VectorXd& x) {
            const Eigen::Vector3d a_n = Rl * (acc - x.segment<3>(4));
            return Eigen::VectorXd(x.segment<2>(1) - half_dt * a_n.head<2>());
          },
          z, R);
      ++(used ? stats_.flow_accepted : stats_.flow_gated);
    }
  }
  prev_frame_ = frame;
  prev_t_ns_ = t_ns;
  q_prev_ = q_now;
  dq_since_ = Eigen::Quaterniond::Identity();
  depth_prev_ = depth;
  depth_var_prev_ = depth_var;
  depth_prev_valid_ = depth_valid;
}

bool AuxEstimator::gatedVelocityUpdate(const UnscentedKalmanFilter::Measurement& h, const Eigen::VectorXd& z,
                                       const Eigen::MatrixXd& R) {
  // The innovation gate is lifted after velocity_gate_streak rejections in a row, so that the
  // filter cannot lock itself out after a real velocity change.
  const double gate = gated_streak_ >= options_.velocity_gate_streak ? 0.0 : options_.velocity_gate;
  const bool used = ukf_.update(h, z, R, gate);
  gated_streak_ = used ? 0 : gated_streak_ + 1;
  return used;
}

void AuxEstimator::depthCorrection(const FeatureFrame& frame, Timestamp t_ns) {
  const Pose& T_ic = *sensors_.T_ic;
  const Eigen::Quaterniond q_now = attitude_.q_wi();
  if (prev_frame_ && ukf_.initialized()) {
    DepthGeometry g;
    const Eigen::Matrix3d R_ic = T_ic.R();
    g.R_c1c0 = R_ic.transpose() * dq_since_.toRotationMatrix().transpose() * R_ic;  // gyro (7.3's R)
    g.dt_s = toSec(t_ns - prev_t_ns_);
    g.T_ic = T_ic;
    g.omega_i = attitude_.rate();
    rollPitchOf(q_prev_.toRotationMatrix(), &g.roll, &g.pitch);
    const DepthVelocityResult r = depthVelocity(*prev_frame_, frame, g, options_.depth);
    if (!r.velocity) {
      if (r.rejected == "too few features") ++stats_.depth_too_few;
      if (r.rejected == "too few inliers") ++stats_.depth_too_few_inliers;
    } else {
      // Observation noise (7.48) as (4.49)-(4.50), on each of the three axes.
      recent_v3_.push_back(r.velocity->v_l);
      while (static_cast<int>(recent_v3_.size()) > options_.velocity_std_window) recent_v3_.pop_front();
      const Eigen::Vector3d sd =
          Eigen::Vector3d::Constant(options_.velocity_sigma_base) +
          options_.velocity_sigma_scale * depthVelocityDeviation(recent_v3_, options_.velocity_std_detrend);
      Eigen::MatrixXd R = r.velocity->cov;
      R.diagonal() += sd.cwiseAbs2();
      const Eigen::VectorXd z = r.velocity->v_l;
      // (7.47) with the flow's timing (the mean velocity over the interval, as in addFeatures).
      const double half_dt = 0.5 * g.dt_s;
      const Eigen::Matrix3d Rl = levelRotation(attitude_.roll(), attitude_.pitch());
      const Eigen::Vector3d acc = last_acc_;
      const double grav = sensors_.gravity;
      const bool used = gatedVelocityUpdate(
          [&](const Eigen::VectorXd& x) {
            return Eigen::VectorXd(depthVelocityPrediction(x, Rl, acc, grav, half_dt));
          },
          z, R);
      ++(used ? stats_.depth_accepted : stats_.depth_gated);
    }
  }
  prev_frame_ = frame;
  prev_t_ns_ = t_ns;
  q_prev_ = q_now;
  dq_since_ = Eigen::Quaterniond::Identity();
}

std::optional<AuxState> AuxEstimator::state() const {
  if (!ukf_.initialized()) return std::nullopt;
  AuxState out;
  const Eigen::VectorXd& m = ukf_.mean();
  const Eigen::MatrixXd& P = ukf_.covariance();
  const double yaw = outputYaw();
  const Eigen::Matrix3d Rz = rotZ(yaw);
  out.x.t_ns = t_ns_;
  out.x.q = Eigen::Quaterniond(rotZ(yaw_offset_) * attitude_.q_wi().toRotationMatrix()).normalized();
  out.x.p = Eigen::Vector3d(p_xy_.x(), p_xy_.y(), height_held_ ? z_hold_ : m(0) + z_offset_);
  out.x.v = Rz * m.segment<3>(1);
  out.x.b_a = m.segment<3>(4);
  out.x.b_w = attitude_.gyroBias();
  out.omega_i = attitude_.rate();
  auto& C = out.covariance;
  C.block<2, 2>(0, 0) = P_xy_;
  C(2, 2) = P(0, 0);
  const double sy2 = options_.yaw_random_walk * options_.yaw_random_walk * toSec(t_ns_ - t_start_ns_);
  C.block<3, 3>(3, 3).diagonal() << std::pow(options_.sigma_roll_pitch_rad, 2), std::pow(options_.sigma_roll_pitch_rad, 2),
      std::pow(options_.sigma_roll_pitch_rad, 2) + sy2;
  C.block<3, 3>(6, 6) = Rz * P.block<3, 3>(1, 1) * Rz.transpose();
  const Eigen::Vector3d c_zv = Rz * P.block<1, 3>(0, 1).transpose();
  C.block<1, 3>(2, 6) = c_zv.transpose();
  C.block<3, 1>(6, 2) = c_zv;
  return out;
}

}  // namespace msvio
