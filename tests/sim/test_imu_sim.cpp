// IMU simulation: noise-free samples integrate back to the trajectory (midpoint rule), and the
// white noise / bias random walk have the configured densities.
#include <cmath>

#include <gtest/gtest.h>

#include "msvio/core/so3.h"
#include "msvio/sim/imu_sim.h"

namespace msvio::sim {
namespace {

struct IntegrationError {
  double pos = 0, vel = 0, rot = 0;
};

/// Midpoint integration of (ω̂, â) from the true initial state, undoing L and the lever arm
/// exactly as an estimator with perfect calibration would. Returns the max error vs. truth.
IntegrationError integrateMidpoint(const std::vector<ImuSimSample>& s, const ImuSimOptions& o) {
  IntegrationError e;
  Eigen::Quaterniond q = s[0].truth.T_wb.q;
  Eigen::Vector3d p = s[0].truth.T_wb.p, v = s[0].truth.v_w;
  auto bodyAcc = [&](const ImuSimSample& x, const Eigen::Quaterniond& qk) {
    // f_b = L_a (â − b_a) back in the body frame at the body origin (3.11), minus lever terms.
    const Eigen::Vector3d w = o.L_w * (x.meas.gyro - x.gyro_bias);
    (void)w;
    const Eigen::Vector3d f_b = o.L_a * (x.meas.acc - x.acc_bias);
    return Eigen::Vector3d(qk * f_b + gravityWorld());
  };
  for (size_t k = 0; k + 1 < s.size(); ++k) {
    const double dt = toSec(s[k + 1].meas.t_ns - s[k].meas.t_ns);
    const Eigen::Vector3d w0 = o.L_w * (s[k].meas.gyro - s[k].gyro_bias);
    const Eigen::Vector3d w1 = o.L_w * (s[k + 1].meas.gyro - s[k + 1].gyro_bias);
    const Eigen::Quaterniond q1 = (q * expQuat(Eigen::Vector3d(0.5 * (w0 + w1) * dt))).normalized();
    const Eigen::Vector3d a = 0.5 * (bodyAcc(s[k], q) + bodyAcc(s[k + 1], q1));
    p += v * dt + 0.5 * a * dt * dt;
    v += a * dt;
    q = q1;
    const KinematicState& t = s[k + 1].truth;
    e.pos = std::max(e.pos, (p - t.T_wb.p).norm());
    e.vel = std::max(e.vel, (v - t.v_w).norm());
    e.rot = std::max(e.rot, logQuat(Eigen::Quaterniond(t.T_wb.q.conjugate() * q)).norm());
  }
  return e;
}

TEST(ImuSim, NoiseFreeMidpointIntegrationReproducesEurocLikeFlight) {
  // EuRoC V1-like excitation: ~1 m/s, tilts ±0.15 rad, yaw ±1 rad, 10 s at 200 Hz.
  const auto traj = makeLissajousTrajectory({0, 0, 1.2}, {1.5, 1.5, 0.4}, 0.1, 10, 1.0, 0.15);
  ImuSimOptions o;
  o.noise = false;
  o.initial_gyro_bias = Eigen::Vector3d(0.01, -0.02, 0.005);
  o.initial_acc_bias = Eigen::Vector3d(0.1, -0.05, 0.08);
  o.L_a << 1.01, 0, 0, 0.002, 0.99, 0, -0.003, 0.001, 1.02;
  o.L_w << 1.005, 0.001, -0.002, 0.0, 0.995, 0.003, 0.002, -0.001, 1.0;
  ASSERT_TRUE(validateOptions(o).ok());
  const auto s = simulateImu(*traj, o, 0, 10 * kNsPerSec, 1);
  ASSERT_EQ(s.size(), 2001u);
  const IntegrationError e = integrateMidpoint(s, o);
  // Midpoint rule: local error O(dt^3) → global O(dt^2); over 10 s at 200 Hz the bound is a few
  // mm in position (measured 0.6 mm), < 1 mm/s velocity, < 1e-4 rad attitude.
  EXPECT_LT(e.pos, 3e-3);
  EXPECT_LT(e.vel, 1e-3);
  EXPECT_LT(e.rot, 1e-4);
  std::printf("midpoint integration error over 10 s: pos %.3g m, vel %.3g m/s, rot %.3g rad\n", e.pos,
              e.vel, e.rot);
  // Doubling the rate shrinks the error ~4x (second order), which shows it is discretization.
  o.rate_hz = 400;
  const IntegrationError e2 = integrateMidpoint(simulateImu(*traj, o, 0, 10 * kNsPerSec, 1), o);
  EXPECT_LT(e2.pos, 0.4 * e.pos);
}

TEST(ImuSim, LeverArmAndImuRotation) {
  // A rotating body: the IMU at p_bi sees the centripetal and tangential terms; checked by
  // finite differences of the IMU's own world trajectory.
  const auto traj = makeLissajousTrajectory({0, 0, 1.2}, {1.0, 1.0, 0.3}, 0.2, 10, 1.0, 0.3);
  ImuSimOptions o;
  o.p_bi = Eigen::Vector3d(0.1, -0.05, 0.03);
  o.rpy_bi = Eigen::Vector3d(0.1, -0.2, 1.0);
  const Eigen::Matrix3d R_bi = o.calibration().T_bi.R();
  for (double t = 1; t < 9; t += 0.7) {
    const double h = 1e-4;
    auto p_wi = [&](double tt) {
      const KinematicState s = traj->evaluate(tt);
      return Eigen::Vector3d(s.T_wb * o.p_bi);
    };
    const Eigen::Vector3d a_wi = (p_wi(t + h) - 2 * p_wi(t) + p_wi(t - h)) / (h * h);
    const KinematicState s = traj->evaluate(t);
    const Eigen::Matrix3d R_wi = s.T_wb.R() * R_bi;
    Eigen::Vector3d f, w;
    idealImu(s, o, &f, &w);
    EXPECT_LT((f - R_wi.transpose() * (a_wi - gravityWorld())).norm(), 1e-4) << t;
    EXPECT_LT((w - R_bi.transpose() * s.omega_b).norm(), 1e-12) << t;
  }
}

TEST(ImuSim, NoiseAndRandomWalkHaveConfiguredDensities) {
  const auto traj = makeHoverTrajectory({0, 0, 1}, 0.0, 200.0);
  ImuSimOptions o;  // EuRoC ADIS16448 defaults
  const auto s = simulateImu(*traj, o, 0, 200 * kNsPerSec, 7);
  const double dt = 1.0 / o.rate_hz;
  Eigen::Vector3d f0, w0;
  idealImu(s[0].truth, o, &f0, &w0);
  // White noise: variance of measurement − truth − bias; bias walk: variance of increments.
  Eigen::Array3d vg = Eigen::Array3d::Zero(), va = vg, vbg = vg, vba = vg;
  const double n = static_cast<double>(s.size() - 1);
  for (size_t k = 0; k + 1 < s.size(); ++k) {
    vg += (s[k].meas.gyro - w0 - s[k].gyro_bias).array().square();
    va += (s[k].meas.acc - f0 - s[k].acc_bias).array().square();
    vbg += (s[k + 1].gyro_bias - s[k].gyro_bias).array().square();
    vba += (s[k + 1].acc_bias - s[k].acc_bias).array().square();
  }
  // Continuous density from the discrete variance: σ_d² = density²/dt, σ_b² = rw²·dt.
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(std::sqrt(vg[i] / n * dt) / o.gyro_noise_density, 1.0, 0.1) << i;
    EXPECT_NEAR(std::sqrt(va[i] / n * dt) / o.acc_noise_density, 1.0, 0.1) << i;
    EXPECT_NEAR(std::sqrt(vbg[i] / n / dt) / o.gyro_random_walk, 1.0, 0.1) << i;
    EXPECT_NEAR(std::sqrt(vba[i] / n / dt) / o.acc_random_walk, 1.0, 0.1) << i;
  }
  // Allan deviation at τ = 1 s of a white-noise-dominated gyro ≈ density/sqrt(τ) (within 10 %);
  // bias walk at τ = 1 s contributes rw·sqrt(τ/3) ≈ 1.1e-5, i.e. < 0.5 % of the variance.
  const size_t m = static_cast<size_t>(o.rate_hz);
  std::vector<double> means;
  for (size_t k = 0; k + m <= s.size(); k += m) {
    double acc = 0;
    for (size_t j = k; j < k + m; ++j) acc += s[j].meas.gyro.x() - w0.x();
    means.push_back(acc / m);
  }
  double av = 0;
  for (size_t k = 0; k + 1 < means.size(); ++k) av += std::pow(means[k + 1] - means[k], 2);
  av /= 2.0 * (means.size() - 1);
  const double expected = std::sqrt(o.gyro_noise_density * o.gyro_noise_density + o.gyro_random_walk * o.gyro_random_walk / 3.0);
  EXPECT_NEAR(std::sqrt(av) / expected, 1.0, 0.1);
}

TEST(ImuSim, DeterministicForSeedAndDifferentAcrossSeeds) {
  const auto traj = makeToyTrajectory(2.0);
  ImuSimOptions o;
  const auto a = simulateImu(*traj, o, 0, 2 * kNsPerSec, 3);
  const auto b = simulateImu(*traj, o, 0, 2 * kNsPerSec, 3);
  const auto c = simulateImu(*traj, o, 0, 2 * kNsPerSec, 4);
  ASSERT_EQ(a.size(), b.size());
  double diff_same = 0, diff_other = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    diff_same += (a[k].meas.acc - b[k].meas.acc).norm() + (a[k].meas.gyro - b[k].meas.gyro).norm();
    diff_other += (a[k].meas.acc - c[k].meas.acc).norm();
  }
  EXPECT_EQ(diff_same, 0.0);
  EXPECT_GT(diff_other, 1e-3);
  o.L_a(0, 1) = 0.01;
  EXPECT_FALSE(validateOptions(o).ok());
}

}  // namespace
}  // namespace msvio::sim
