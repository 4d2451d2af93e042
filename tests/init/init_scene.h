#pragma once
// A synthetic initialization window: the analytic IMU-test trajectory, a forward-looking camera,
// landmarks on a shell around the flight, noisy normalized observations and IMU samples.

#include <random>
#include <vector>

#include "imu/analytic_trajectory.h"
#include "msvio/init/initializer.h"

namespace msvio::test {

struct InitScene {
  AnalyticTrajectory traj;
  Pose T_bc;
  double focal = 460.0;
  std::vector<Eigen::Vector3d> landmarks;
  std::vector<InitKeyframe> keyframes;
  std::vector<ImuSample> imu;
  Eigen::Vector3d b_a{0.02, -0.01, 0.015};
  Eigen::Vector3d b_w{0.01, -0.015, 0.02};

  /// n keyframes spaced dt apart starting at t0, pixel noise sigma_px.
  InitScene(int n, double t0, double dt, double sigma_px, uint32_t seed, bool static_body = false) {
    std::mt19937 rng(seed);
    if (static_body) {
      traj.A.setZero();
      traj.a1 = traj.b1 = traj.c1 = 0.0;
    }
    Eigen::Matrix3d R_bc;
    R_bc.col(0) = Eigen::Vector3d(0, -1, 0);
    R_bc.col(1) = Eigen::Vector3d(0, 0, -1);
    R_bc.col(2) = Eigen::Vector3d(1, 0, 0);
    T_bc = Pose(Eigen::Quaterniond(R_bc), Eigen::Vector3d(0.05, 0.01, -0.02));
    std::uniform_real_distribution<double> u(-1.0, 1.0), r(3.0, 8.0);
    for (int i = 0; i < 3000; ++i) {
      Eigen::Vector3d d(u(rng), u(rng), 0.5 * u(rng));
      landmarks.push_back(d.normalized() * r(rng));
    }
    std::normal_distribution<double> noise(0.0, sigma_px / focal);
    for (int k = 0; k < n; ++k) {
      const double t = t0 + k * dt;
      InitKeyframe kf;
      kf.t_ns = fromSec(t);
      const Pose T_wb(traj.q(t), traj.p(t));
      const Pose T_cw = (T_wb * T_bc).inverse();
      for (size_t id = 0; id < landmarks.size(); ++id) {
        const Eigen::Vector3d pc = T_cw * landmarks[id];
        if (pc.z() < 0.5) continue;
        const Eigen::Vector2d xn = pc.head<2>() / pc.z();
        if (std::abs(xn.x()) > 0.55 || std::abs(xn.y()) > 0.4) continue;
        kf.observations.features[static_cast<int64_t>(id)] = xn + Eigen::Vector2d(noise(rng), noise(rng));
      }
      keyframes.push_back(std::move(kf));
    }
    imu = traj.samples(t0 - 0.05, t0 + (n - 1) * dt + 0.05, 200.0, b_a, b_w);
  }

  std::vector<Preintegrator> preintegrations(const ImuOptions& o) const {
    std::vector<Preintegrator> out;
    for (size_t k = 0; k + 1 < keyframes.size(); ++k) {
      auto p = Preintegrator::fromBuffer(o, imu, keyframes[k].t_ns, keyframes[k + 1].t_ns, Eigen::Vector3d::Zero(),
                                         Eigen::Vector3d::Zero());
      out.push_back(std::move(*p));
    }
    return out;
  }

  /// Ground-truth body pose k in the level frame of 3.7.4 (origin and yaw of body 0).
  Pose truthInInitFrame(size_t k) const {
    const double t0 = toSec(keyframes[0].t_ns), t = toSec(keyframes[k].t_ns);
    const Pose T_wb0(traj.q(t0), traj.p(t0));
    const Pose T_w2_w(Eigen::Quaterniond(rotZ(-yawOf(T_wb0.R()))), Eigen::Vector3d::Zero());
    const Pose T = T_w2_w * Pose(traj.q(t), traj.p(t) - T_wb0.p);
    return T;
  }
  Eigen::Vector3d truthVelocityInInitFrame(size_t k) const {
    const double t0 = toSec(keyframes[0].t_ns), t = toSec(keyframes[k].t_ns);
    return rotZ(-yawOf(traj.R(t0))) * traj.v(t);
  }
};

}  // namespace msvio::test
