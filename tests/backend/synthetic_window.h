#pragma once
// A synthetic sliding-window problem shared by the back-end tests and bench/bench_pipeline.cpp.
#include <cmath>
#include <map>
#include <memory>
#include <random>
#include <vector>

#include "msvio/backend/sliding_window.h"
#include "msvio/core/so3.h"

namespace msvio::test {

// A 1 m/s sweep with gentle yaw past a shell of landmarks: 10 Hz keyframes, 200 Hz IMU, 1 px
// observation noise; the initial guesses from keyframe 1 on are 2 cm off in position.
// camera_delay_s: each image shows the scene camera_delay_s after its keyframe's (IMU-clock) time,
// as a camera whose time offset is under-estimated by that much; observations then carry their
// normalized-plane velocity (E.16, by differentiating the projection).
struct SyntheticFlight {
  std::vector<NavState> states;
  std::vector<NavState> truth;  ///< the true keyframe states (states: the initial guesses)
  std::map<int64_t, Eigen::Vector3d> landmarks;  ///< the true landmarks (world), by feature id
  std::vector<std::vector<WindowObservation>> obs;
  std::vector<ImuSample> imu;
  CameraCalibration cam;
  ImuOptions imu_opts;

  /// tilt_rad: amplitude of a roll and pitch oscillation on top of the yaw (0: yaw only), the
  /// rotational excitation that makes a camera's extrinsic translation observable.
  /// pixel_noise_px: σ of the observation noise [px].
  explicit SyntheticFlight(int keyframes, uint32_t seed = 3, double camera_delay_s = 0.0, double tilt_rad = 0.0,
                           double pixel_noise_px = 1.0) {
    Eigen::Matrix3d R_bc;
    R_bc.col(0) = Eigen::Vector3d(0, -1, 0);
    R_bc.col(1) = Eigen::Vector3d(0, 0, -1);
    R_bc.col(2) = Eigen::Vector3d(1, 0, 0);
    cam.T_bc = Pose(Eigen::Quaterniond(R_bc), Eigen::Vector3d(0.05, 0.0, 0.0));
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0), r(3.0, 8.0);
    std::normal_distribution<double> n(0.0, 1.0);
    std::vector<Eigen::Vector3d> lm;
    for (int i = 0; i < 1500; ++i) lm.push_back(Eigen::Vector3d(u(rng), u(rng), 0.5 * u(rng)).normalized() * r(rng));
    for (size_t i = 0; i < lm.size(); ++i) landmarks[static_cast<int64_t>(i)] = lm[i];
    auto p = [](double t) { return Eigen::Vector3d(std::sin(t), 0.8 * std::cos(0.9 * t), 0.2 * std::sin(1.7 * t)); };
    auto v = [](double t) { return Eigen::Vector3d(std::cos(t), -0.72 * std::sin(0.9 * t), 0.34 * std::cos(1.7 * t)); };
    auto a = [](double t) {
      return Eigen::Vector3d(-std::sin(t), -0.648 * std::cos(0.9 * t), -0.578 * std::sin(1.7 * t));
    };
    const double wz = 0.3;  // yaw rate [rad/s]
    // R(t) = Rz(wz t) Rx(β(t)) Ry(γ(t)), β = tilt sin(1.3 t), γ = 0.8 tilt sin(1.7 t); body rate
    // ω = Ryᵀ Rxᵀ [0, 0, wz] + Ryᵀ [β̇, 0, 0] + [0, γ̇, 0].
    auto beta = [tilt_rad](double t) { return tilt_rad * std::sin(1.3 * t); };
    auto gamma = [tilt_rad](double t) { return 0.8 * tilt_rad * std::sin(1.7 * t); };
    auto q = [wz, tilt_rad, beta, gamma](double t) {
      if (tilt_rad == 0.0) return Eigen::Quaterniond(rotZ(wz * t));
      return Eigen::Quaterniond(rotZ(wz * t) * Eigen::AngleAxisd(beta(t), Eigen::Vector3d::UnitX()).toRotationMatrix() *
                                Eigen::AngleAxisd(gamma(t), Eigen::Vector3d::UnitY()).toRotationMatrix());
    };
    auto omega = [wz, tilt_rad, beta, gamma](double t) -> Eigen::Vector3d {
      if (tilt_rad == 0.0) return Eigen::Vector3d(0, 0, wz);
      const Eigen::Matrix3d Rx = Eigen::AngleAxisd(beta(t), Eigen::Vector3d::UnitX()).toRotationMatrix();
      const Eigen::Matrix3d Ry = Eigen::AngleAxisd(gamma(t), Eigen::Vector3d::UnitY()).toRotationMatrix();
      const double db = 1.3 * tilt_rad * std::cos(1.3 * t), dg = 1.7 * 0.8 * tilt_rad * std::cos(1.7 * t);
      return Ry.transpose() * Rx.transpose() * Eigen::Vector3d(0, 0, wz) + Ry.transpose() * Eigen::Vector3d(db, 0, 0) +
             Eigen::Vector3d(0, dg, 0);
    };
    const double t_end = 0.1 * (keyframes - 1);
    for (int k = 0; k <= static_cast<int>(t_end * 200) + 1; ++k) {
      const double t = k / 200.0;
      ImuSample s;
      s.t_ns = fromSec(t);
      s.gyro = omega(t);
      s.acc = q(t).conjugate() * (a(t) - Eigen::Vector3d(0, 0, -9.81));
      imu.push_back(s);
    }
    auto project = [&](double t, const Eigen::Vector3d& l) {
      const Eigen::Vector3d pc = (Pose(q(t), p(t)) * cam.T_bc).inverse() * l;
      return Eigen::Vector3d(pc.x() / pc.z(), pc.y() / pc.z(), pc.z());
    };
    for (int k = 0; k < keyframes; ++k) {
      const double t = 0.1 * k;
      NavState x;
      x.t_ns = fromSec(t);
      x.p = p(t) + (k > 0 ? 0.02 : 0.0) * Eigen::Vector3d(n(rng), n(rng), n(rng));
      x.q = q(t);
      x.v = v(t);
      states.push_back(x);
      truth.push_back(x);
      truth.back().p = p(t);
      std::vector<WindowObservation> o;
      const double t_image = t + camera_delay_s;
      for (size_t id = 0; id < lm.size(); ++id) {
        const Eigen::Vector3d pc = project(t_image, lm[id]);
        if (pc.z() < 0.5 || std::abs(pc.x()) > 0.7 || std::abs(pc.y()) > 0.45) continue;
        WindowObservation w{0, static_cast<int64_t>(id), pc.head<2>() + pixel_noise_px * Eigen::Vector2d(n(rng), n(rng)) / cam.fx};
        if (camera_delay_s != 0.0) {
          const double h = 1e-4;
          w.velocity = (project(t_image + h, lm[id]) - project(t_image - h, lm[id])).head<2>() / (2.0 * h);
        }
        o.push_back(w);
      }
      obs.push_back(std::move(o));
    }
  }

  Preintegrator preintegration(size_t k) const {
    return *Preintegrator::fromBuffer(imu_opts, imu, states[k - 1].t_ns, states[k].t_ns, Eigen::Vector3d::Zero(),
                                      Eigen::Vector3d::Zero());
  }
  /// A window initialized with the first n keyframes (all when n = 0); `status` (optional)
  /// receives the initialization's outcome.
  std::unique_ptr<SlidingWindow> start(const SlidingWindowOptions& wo, size_t n = 0, Status* status = nullptr) const {
    if (n == 0) n = states.size();
    auto w = std::make_unique<SlidingWindow>(wo, imu_opts, std::vector<CameraCalibration>{cam});
    std::vector<Preintegrator> pre;
    for (size_t k = 1; k < n; ++k) pre.push_back(preintegration(k));
    const std::vector<NavState> s(states.begin(), states.begin() + static_cast<long>(n));
    const std::vector<std::vector<WindowObservation>> o(obs.begin(), obs.begin() + static_cast<long>(n));
    const Status st = w->initialize(s, o, std::move(pre), {});
    if (status != nullptr) *status = st;
    return w;
  }
  Status add(SlidingWindow& w, size_t k) const { return w.addKeyframe(states[k], obs[k], preintegration(k)); }
};

/// The window's keyframe states (p, q, v), flattened: for bit-for-bit comparisons of two runs.
inline std::vector<double> windowStateBits(const SlidingWindow& w) {
  std::vector<double> bits;
  for (size_t k = 0; k < w.size(); ++k) {
    const NavState x = w.state(k);
    bits.insert(bits.end(), x.p.data(), x.p.data() + 3);
    bits.insert(bits.end(), x.q.coeffs().data(), x.q.coeffs().data() + 4);
    bits.insert(bits.end(), x.v.data(), x.v.data() + 3);
  }
  return bits;
}

}  // namespace msvio::test
