#include "msvio/eval/synthetic.h"

#include <cmath>
#include <random>

#include "msvio/core/so3.h"

namespace msvio::eval {
namespace {
constexpr double kGravity = 9.81;
constexpr double kTwoPi = 2.0 * M_PI;
// Lissajous periods [s] and amplitudes [m]: stays within 0.7 m of the walls of a 5x5x3 m room.
constexpr double kPx = 12.0, kPy = 8.0, kPz = 15.0;
constexpr double kAx = 1.8, kAy = 1.8, kAz = 0.8;
}  // namespace

Pose roomFlightPose(double t) {
  const double wx = kTwoPi / kPx, wy = kTwoPi / kPy, wz = kTwoPi / kPz;
  const Eigen::Vector3d p(2.5 + kAx * std::sin(wx * t), 2.5 + kAy * std::sin(wy * t + 0.5),
                          1.5 + kAz * std::sin(wz * t));
  const Eigen::Vector3d a(-kAx * wx * wx * std::sin(wx * t), -kAy * wy * wy * std::sin(wy * t + 0.5),
                          -kAz * wz * wz * std::sin(wz * t));
  // Multirotor attitude: thrust (body z) along a + g e_z; yaw a sum of slow sines.
  const Eigen::Vector3d z_b = (a + kGravity * Eigen::Vector3d::UnitZ()).normalized();
  const double yaw = 0.8 * std::sin(kTwoPi * t / 20.0) + 0.4 * std::sin(kTwoPi * t / 6.5 + 1.0);
  const Eigen::Vector3d x_c(std::cos(yaw), std::sin(yaw), 0.0);
  const Eigen::Vector3d y_b = z_b.cross(x_c).normalized();
  const Eigen::Vector3d x_b = y_b.cross(z_b);
  Eigen::Matrix3d R;
  R.col(0) = x_b;
  R.col(1) = y_b;
  R.col(2) = z_b;
  return Pose(Eigen::Quaterniond(R).normalized(), p);
}

Trajectory roomFlightTrajectory(double duration, double rate, Timestamp t0_ns) {
  Trajectory out;
  const auto n = static_cast<std::size_t>(std::floor(duration * rate)) + 1;
  out.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / rate;
    out.push_back({t0_ns + fromSec(t), roomFlightPose(t)});
  }
  return out;
}

SyntheticEstimate makeSyntheticEstimate(double duration, Timestamp t0_ns, const SyntheticEstimateOptions& o,
                                        uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  auto gauss3 = [&]() { return Eigen::Vector3d(n01(rng), n01(rng), n01(rng)); };
  SyntheticEstimate s;
  s.T_est_gt = Pose(Eigen::Quaterniond(rotZ(o.frame_yaw)), o.frame_translation);
  const Eigen::Matrix3d R_eg = s.T_est_gt.R();
  const Eigen::Vector3d walk_scale(o.position_random_walk, o.position_random_walk, 0.5 * o.position_random_walk);
  Eigen::Vector3d drift_p = Eigen::Vector3d::Zero();
  double drift_yaw = 0.0;
  const double dt = 1.0 / o.rate;
  const auto n = static_cast<std::size_t>(std::floor(duration * o.rate)) + 1;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * dt;
    if (i > 0) {
      drift_p += walk_scale.cwiseProduct(gauss3()) * std::sqrt(dt);
      drift_yaw += o.yaw_random_walk * std::sqrt(dt) * n01(rng);
    }
    const Pose truth = roomFlightPose(t);
    // Perturbed pose in the ground-truth frame: R = Rz(δψ) R_gt Exp(n_θ), p = p_gt + δp + n_p.
    const Eigen::Vector3d n_theta = o.rotation_noise * gauss3();
    const Eigen::Vector3d n_p = o.position_noise * gauss3();
    const Eigen::Matrix3d R = rotZ(drift_yaw) * truth.R() * expSO3(n_theta);
    const Pose perturbed(Eigen::Quaterniond(R).normalized(), truth.p + drift_p + n_p);
    const Timestamp t_gt = t0_ns + fromSec(t);
    s.estimate.push_back({t_gt - fromSec(o.time_offset), s.T_est_gt * perturbed});

    // The covariance of exactly that error model (first-order in the rotation terms).
    io::StampedCovariance c;
    c.t_ns = s.estimate.back().t_ns;
    const Eigen::Vector3d var_walk = walk_scale.cwiseAbs2() * t;
    const Eigen::Matrix3d S_pp_gt =
        Eigen::Matrix3d(var_walk.asDiagonal()) + o.position_noise * o.position_noise * Eigen::Matrix3d::Identity();
    c.cov.topLeftCorner<3, 3>() = R_eg * S_pp_gt * R_eg.transpose();
    // Yaw drift about world z is the body-frame perturbation R^T e_z δψ.
    const Eigen::Vector3d u = R.transpose() * Eigen::Vector3d::UnitZ();
    c.cov.bottomRightCorner<3, 3>() = o.yaw_random_walk * o.yaw_random_walk * t * (u * u.transpose()) +
                                      o.rotation_noise * o.rotation_noise * Eigen::Matrix3d::Identity();
    s.covariance.push_back(c);
  }
  return s;
}

}  // namespace msvio::eval
