// The complementary attitude filter (aux/attitude_filter.h, thesis 4.3.4).
#include "msvio/aux/attitude_filter.h"

#include <cmath>

#include "msvio/core/so3.h"

namespace msvio {

void AttitudeFilter::add(const ImuSample& s, const Eigen::Vector3d& a_lin_w) {
  if (!initialized_) {
    q_ = Eigen::Quaterniond(levelRotationFromGravity(-s.acc));
    t_ns_ = s.t_ns;
    last_gyro_ = s.gyro;
    omega_ = s.gyro - b_w_;
    initialized_ = true;
    return;
  }
  const double dt = toSec(s.t_ns - t_ns_);
  t_ns_ = s.t_ns;
  if (!(dt > 0.0)) return;
  omega_ = s.gyro - b_w_;
  const Eigen::Vector3d w_mid = 0.5 * (last_gyro_ + s.gyro) - b_w_;
  last_gyro_ = s.gyro;
  q_ = (q_ * expQuat(Eigen::Vector3d(w_mid * dt))).normalized();
  const Eigen::Vector3d f =
      options_.compensate_acceleration ? Eigen::Vector3d(s.acc - q_.conjugate() * a_lin_w) : s.acc;
  const double an = f.norm();
  if (an > 0.0 && std::abs(an - g_) <= options_.acc_norm_tolerance * g_) {
    const Eigen::Vector3d up_w = q_ * (f / an);
    const Eigen::Vector3d e = up_w.cross(Eigen::Vector3d::UnitZ());
    q_ = (expQuat(Eigen::Vector3d(options_.gain * dt * e)) * q_).normalized();
    b_w_ -= options_.bias_gain * dt * (q_.conjugate() * e);
  }
}

double AttitudeFilter::roll() const {
  const Eigen::Matrix3d R = q_.toRotationMatrix();
  return std::atan2(R(2, 1), R(2, 2));
}
double AttitudeFilter::pitch() const {
  const Eigen::Matrix3d R = q_.toRotationMatrix();
  return -std::asin(std::max(-1.0, std::min(1.0, R(2, 0))));
}
double AttitudeFilter::yaw() const { return yawOf(q_.toRotationMatrix()); }

}  // namespace msvio
