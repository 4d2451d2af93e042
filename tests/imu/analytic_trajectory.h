#pragma once
// A smooth analytic body trajectory with closed-form velocity, acceleration and angular rate,
// used as ground truth for IMU tests (and by tests/backend).
//   p(t) = (A_x sin(w_x t + φ_x), A_y cos(w_y t + φ_y), A_z sin(w_z t + φ_z))
//   R(t) = Rz(a(t)) Ry(b(t)) Rx(c(t)),  a = a0 + a1 sin(w_a t), b = b1 sin(w_b t), c = c1 cos(w_c t)
//   ω_b = Rx^T Ry^T (0, 0, ȧ) + Rx^T (0, ḃ, 0) + (ċ, 0, 0),   f_b = R^T (p̈ − g).

#include <cmath>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "msvio/core/measurements.h"
#include "msvio/core/so3.h"
#include "msvio/core/time.h"

namespace msvio::test {

struct AnalyticTrajectory {
  Eigen::Vector3d A{1.0, 0.8, 0.3}, w{1.1, 0.9, 1.7}, ph{0.1, 0.2, 0.3};
  double a0 = 0.3, a1 = 0.6, wa = 0.8, b1 = 0.25, wb = 1.3, c1 = 0.2, wc = 1.1;
  Eigen::Vector3d g{0.0, 0.0, -9.81};

  static AnalyticTrajectory random(std::mt19937& rng) {
    std::uniform_real_distribution<double> u(0.5, 1.5);
    AnalyticTrajectory t;
    for (int i = 0; i < 3; ++i) {
      t.A[i] *= u(rng);
      t.w[i] *= u(rng);
      t.ph[i] *= u(rng);
    }
    t.a0 *= u(rng);
    t.a1 *= u(rng);
    t.wa *= u(rng);
    t.b1 *= u(rng);
    t.wb *= u(rng);
    t.c1 *= u(rng);
    t.wc *= u(rng);
    return t;
  }

  Eigen::Vector3d p(double t) const {
    return {A.x() * std::sin(w.x() * t + ph.x()), A.y() * std::cos(w.y() * t + ph.y()),
            A.z() * std::sin(w.z() * t + ph.z())};
  }
  Eigen::Vector3d v(double t) const {
    return {A.x() * w.x() * std::cos(w.x() * t + ph.x()), -A.y() * w.y() * std::sin(w.y() * t + ph.y()),
            A.z() * w.z() * std::cos(w.z() * t + ph.z())};
  }
  Eigen::Vector3d acc(double t) const {
    return {-A.x() * w.x() * w.x() * std::sin(w.x() * t + ph.x()),
            -A.y() * w.y() * w.y() * std::cos(w.y() * t + ph.y()),
            -A.z() * w.z() * w.z() * std::sin(w.z() * t + ph.z())};
  }
  double ya(double t) const { return a0 + a1 * std::sin(wa * t); }
  double yb(double t) const { return b1 * std::sin(wb * t); }
  double yc(double t) const { return c1 * std::cos(wc * t); }
  static Eigen::Matrix3d rx(double c) { return Eigen::AngleAxisd(c, Eigen::Vector3d::UnitX()).toRotationMatrix(); }
  static Eigen::Matrix3d ry(double b) { return Eigen::AngleAxisd(b, Eigen::Vector3d::UnitY()).toRotationMatrix(); }
  Eigen::Matrix3d R(double t) const { return rotZ(ya(t)) * ry(yb(t)) * rx(yc(t)); }
  Eigen::Quaterniond q(double t) const { return Eigen::Quaterniond(R(t)).normalized(); }
  Eigen::Vector3d omega(double t) const {
    const double da = a1 * wa * std::cos(wa * t), db = b1 * wb * std::cos(wb * t), dc = -c1 * wc * std::sin(wc * t);
    const Eigen::Matrix3d Rx = rx(yc(t)), Ry = ry(yb(t));
    return Rx.transpose() * Ry.transpose() * Eigen::Vector3d(0, 0, da) + Rx.transpose() * Eigen::Vector3d(0, db, 0) +
           Eigen::Vector3d(dc, 0, 0);
  }
  /// Specific force in the body frame [m/s^2].
  Eigen::Vector3d specificForce(double t) const { return R(t).transpose() * (acc(t) - g); }

  /// Noise-free samples at `rate_hz` over [t0, t1] (both included when on the grid), read by an IMU
  /// with intrinsics L_a, L_w and constant biases.
  std::vector<ImuSample> samples(double t0, double t1, double rate_hz, const Eigen::Vector3d& b_a,
                                 const Eigen::Vector3d& b_w,
                                 const Eigen::Matrix3d& L_a = Eigen::Matrix3d::Identity(),
                                 const Eigen::Matrix3d& L_w = Eigen::Matrix3d::Identity()) const {
    std::vector<ImuSample> out;
    const Timestamp t0n = fromSec(t0), t1n = fromSec(t1);
    const Timestamp step = fromSec(1.0 / rate_hz);
    const Eigen::Matrix3d La_inv = L_a.inverse(), Lw_inv = L_w.inverse();
    for (Timestamp t = t0n; t <= t1n; t += step) {
      ImuSample s;
      s.t_ns = t;
      s.acc = La_inv * specificForce(toSec(t)) + b_a;
      s.gyro = Lw_inv * omega(toSec(t)) + b_w;
      out.push_back(s);
    }
    return out;
  }
};

/// Uniform random vector in [-scale, scale]^3 (test states).
inline Eigen::Vector3d randVec(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  return scale * Eigen::Vector3d(u(rng), u(rng), u(rng));
}

/// A number in scientific notation for failure messages.
inline std::string toSci(double v) {
  std::ostringstream os;
  os << std::scientific << v;
  return os.str();
}

}  // namespace msvio::test
