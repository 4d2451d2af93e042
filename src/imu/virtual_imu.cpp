#include "msvio/imu/virtual_imu.h"

#include "msvio/core/time.h"

namespace msvio {

ImuSample virtualBodySample(const ImuSample& s_i, const Eigen::Vector3d& omega_dot_i, const Pose& T_bi) {
  const Eigen::Matrix3d R_bi = T_bi.R();
  const Eigen::Vector3d p_ib = -R_bi.transpose() * T_bi.p;
  const Eigen::Vector3d& w = s_i.gyro;
  ImuSample out;
  out.t_ns = s_i.t_ns;
  out.acc = R_bi * (s_i.acc + omega_dot_i.cross(p_ib) + w.cross(w.cross(p_ib)));  // (3.80)
  out.gyro = R_bi * w;                                                              // (3.81)
  return out;
}

namespace {
Eigen::Vector3d rateDerivative(const ImuSample& a, const ImuSample& b) {
  const double dt = toSec(b.t_ns - a.t_ns);
  if (dt <= 0.0) return Eigen::Vector3d::Zero();
  return (b.gyro - a.gyro) / dt;
}
}  // namespace

std::optional<ImuSample> VirtualImu::push(const ImuSample& s_i) {
  std::optional<ImuSample> out;
  if (curr_) {
    // Central difference over (k−1, k+1) when k−1 exists, else forward difference (k, k+1).
    const Eigen::Vector3d wdot = prev_ ? rateDerivative(*prev_, s_i) : rateDerivative(*curr_, s_i);
    out = virtualBodySample(*curr_, wdot, T_bi_);
  }
  prev_ = curr_;
  curr_ = s_i;
  return out;
}

std::vector<ImuSample> VirtualImu::convert(const std::vector<ImuSample>& samples_i, const Pose& T_bi) {
  std::vector<ImuSample> out;
  out.reserve(samples_i.size());
  VirtualImu v(T_bi);
  for (const auto& s : samples_i) {
    if (auto b = v.push(s)) out.push_back(*b);
  }
  if (samples_i.size() >= 2) {
    const size_t n = samples_i.size();
    out.push_back(virtualBodySample(samples_i[n - 1], rateDerivative(samples_i[n - 2], samples_i[n - 1]), T_bi));
  } else if (samples_i.size() == 1) {
    out.push_back(virtualBodySample(samples_i[0], Eigen::Vector3d::Zero(), T_bi));
  }
  return out;
}

}  // namespace msvio
