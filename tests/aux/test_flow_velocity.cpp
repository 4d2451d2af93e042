// flowVelocity (aux/flow_velocity.h, thesis 4.3.1): the horizontal velocity from synthetic
// planar-ground observations of a tilted, rotating, translating downward camera; its Jacobian
// against central differences; its covariance against the spread of noisy trials; the rejection
// of a non-planar scene and of too few features.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <deque>
#include <random>

#include "msvio/aux/flow_velocity.h"
#include "msvio/core/so3.h"

namespace msvio {
namespace {

const Pose kTic(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())), Eigen::Vector3d(0.02, 0.01, -0.05));

struct Scene {
  FeatureFrame f0, f1;
  FlowGeometry g;
  Eigen::Vector2d v_true;  // level-frame horizontal IMU velocity
};

/// Two frames dt apart of n ground points (a box top at `box_z` covers x > 0 when box_z > 0).
Scene makeScene(std::mt19937& rng, int n, double noise, double box_z = 0.0) {
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::normal_distribution<double> N(0.0, 1.0);
  Scene s;
  const double roll = 0.15 * U(rng), pitch = 0.15 * U(rng), yaw = M_PI * U(rng);
  const Eigen::Matrix3d R_wi0 = rotZ(yaw) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()).toRotationMatrix() *
                                Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Vector3d p_wi0(0.1, 0.2, 1.0 + 0.5 * U(rng));
  const Eigen::Vector3d w_i = 0.3 * Eigen::Vector3d(U(rng), U(rng), U(rng));
  const Eigen::Vector3d v_w(0.8 * U(rng), 0.8 * U(rng), 0.2 * U(rng));
  const double dt = 0.05;
  const Eigen::Matrix3d R_wi1 = R_wi0 * expSO3(Eigen::Vector3d(w_i * dt));
  const Eigen::Vector3d p_wi1 = p_wi0 + v_w * dt;
  const Eigen::Matrix3d R_wc0 = R_wi0 * kTic.R(), R_wc1 = R_wi1 * kTic.R();
  const Eigen::Vector3d c0 = p_wi0 + R_wi0 * kTic.p, c1 = p_wi1 + R_wi1 * kTic.p;
  s.f0.t_ns = 0;
  s.f1.t_ns = 50'000'000;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d ray_w = R_wc0 * Eigen::Vector3d(0.5 * U(rng), 0.5 * U(rng), 1.0);
    double lambda = -c0.z() / ray_w.z();
    Eigen::Vector3d X = c0 + lambda * ray_w;
    if (box_z > 0.0 && X.x() > 0.1) {
      lambda = (box_z - c0.z()) / ray_w.z();
      X = c0 + lambda * ray_w;
    }
    const Eigen::Vector3d X0 = R_wc0.transpose() * (X - c0), X1 = R_wc1.transpose() * (X - c1);
    FeatureObservation a, b;
    a.id = b.id = k;
    a.xn = X0.head<2>() / X0.z() + noise * Eigen::Vector2d(N(rng), N(rng));
    b.xn = X1.head<2>() / X1.z() + noise * Eigen::Vector2d(N(rng), N(rng));
    s.f0.features.push_back(a);
    s.f1.features.push_back(b);
  }
  s.g.R_c1c0 = R_wc1.transpose() * R_wc0;
  s.g.n_c0 = R_wc0.transpose() * Eigen::Vector3d(0, 0, -1);
  s.g.depth_m = c0.z();
  s.g.dt_s = dt;
  s.g.T_ic = kTic;
  s.g.omega_i = w_i;
  s.g.roll = roll;
  s.g.pitch = pitch;
  s.v_true = (rotZ(-yaw) * v_w).head<2>();
  return s;
}

TEST(FlowVelocity, RecoversTheLevelVelocityOnPlanarGround) {
  std::mt19937 rng(11);
  for (int k = 0; k < 50; ++k) {
    const Scene s = makeScene(rng, 60, 0.0);
    const FlowVelocityResult r = flowVelocity(s.f0, s.f1, s.g, FlowVelocityOptions{});
    ASSERT_TRUE(r.velocity) << r.rejected;
    EXPECT_EQ(r.inliers, 60);
    // The model is exact up to the lever arm's second order in ω Δt.
    EXPECT_LT((r.velocity->v_l - s.v_true).norm(), 2e-3) << "scene " << k;
  }
}

TEST(FlowVelocity, JacobianMatchesCentralDifferences) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int k = 0; k < 50; ++k) {
    const Scene s = makeScene(rng, 5, 0.0);
    const Eigen::Vector3d u(0.05 * U(rng), 0.05 * U(rng), 0.02 * U(rng));
    const double d = 1.0 + 0.5 * U(rng);
    Eigen::Matrix<double, 2, 4> J;
    (void)levelVelocityFromFlow(u, d, s.g, &J);
    const double h = 1e-6;
    for (int i = 0; i < 4; ++i) {
      Eigen::Vector4d xp, xm;
      xp << u, d;
      xm = xp;
      xp(i) += h;
      xm(i) -= h;
      const Eigen::Vector2d num = (levelVelocityFromFlow(xp.head<3>(), xp(3), s.g) -
                                   levelVelocityFromFlow(xm.head<3>(), xm(3), s.g)) / (2 * h);
      EXPECT_LT((J.col(i) - num).norm(), 1e-6 * (1.0 + num.norm())) << "sample " << k << " column " << i;
    }
  }
}

TEST(FlowVelocity, CovarianceMatchesTheSpreadOfNoisyTrials) {
  std::mt19937 rng(13);
  FlowVelocityOptions o;
  o.pixel_sigma = 1e-6;  // the residuals alone set the noise
  double nees = 0.0;
  const int trials = 300;
  for (int k = 0; k < trials; ++k) {
    const Scene s = makeScene(rng, 50, 0.0008);  // ~0.4 px at f = 458
    const FlowVelocityResult r = flowVelocity(s.f0, s.f1, s.g, o);
    ASSERT_TRUE(r.velocity) << r.rejected;
    const Eigen::Vector2d e = r.velocity->v_l - s.v_true;
    nees += e.dot(r.velocity->cov.inverse() * e);
  }
  nees /= trials;
  // 2 dof; both frames are noisy while the fit treats one, so it is near 2 but not exact.
  EXPECT_GT(nees, 1.4);
  EXPECT_LT(nees, 3.0);
}

TEST(FlowVelocity, RejectsAGroundThatIsNotPlanar) {
  std::mt19937 rng(14);
  FlowVelocityOptions o;
  int rejected = 0;
  for (int k = 0; k < 20; ++k) {
    const Scene s = makeScene(rng, 60, 0.0, /*box_z=*/0.5);
    const FlowVelocityResult r = flowVelocity(s.f0, s.f1, s.g, o);
    if (!r.velocity) {
      EXPECT_TRUE(r.rejected == "ground not planar" || r.rejected == "too few features") << r.rejected;
      ++rejected;
    }
  }
  // A slow, nearly pure rotation can make the box's parallax invisible; most scenes move enough.
  EXPECT_GE(rejected, 15);
}

TEST(FlowVelocity, RejectsTooFewFeaturesAndTooLow) {
  std::mt19937 rng(15);
  const Scene s = makeScene(rng, 8, 0.0);
  FlowVelocityResult r = flowVelocity(s.f0, s.f1, s.g, FlowVelocityOptions{});
  EXPECT_FALSE(r.velocity);
  EXPECT_EQ(r.rejected, "too few features");
  EXPECT_EQ(r.shared, 8);
  Scene t = makeScene(rng, 60, 0.0);
  t.g.depth_m = 0.01;
  r = flowVelocity(t.f0, t.f1, t.g, FlowVelocityOptions{});
  EXPECT_FALSE(r.velocity);
  EXPECT_EQ(r.rejected, "too low");
  // Tracks lost between the frames do not count.
  Scene u = makeScene(rng, 60, 0.0);
  u.f1.features.resize(10);
  r = flowVelocity(u.f0, u.f1, u.g, FlowVelocityOptions{});
  EXPECT_EQ(r.shared, 10);
  EXPECT_EQ(r.rejected, "too few features");
}

TEST(FlowVelocity, DetrendedDeviationIgnoresAccelerationAndMeasuresTheNoise) {
  // (4.49): 10 velocities of a 1.7 m/s² acceleration at 20 Hz, without and with white noise.
  std::mt19937 rng(5);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::deque<Eigen::Vector2d> ramp;
  for (int k = 0; k < 10; ++k) ramp.emplace_back(1.7 * 0.05 * k, -0.3);
  const Eigen::Vector2d thesis = flowVelocityDeviation(ramp, false);
  EXPECT_NEAR(thesis.x(), 1.7 * 0.05 * std::sqrt(99.0 / 12.0), 1e-12);  // the motion taken for noise
  EXPECT_NEAR(thesis.y(), 0.0, 1e-12);
  EXPECT_LT(flowVelocityDeviation(ramp, true).norm(), 1e-12);
  // White noise of σ = 0.03 on the ramp: the detrended deviation measures σ (averaged over draws).
  const double sigma = 0.03;
  Eigen::Vector2d mean_var = Eigen::Vector2d::Zero();
  const int trials = 2000;
  for (int t = 0; t < trials; ++t) {
    std::deque<Eigen::Vector2d> v = ramp;
    for (auto& x : v) x += sigma * Eigen::Vector2d(n01(rng), n01(rng));
    mean_var += flowVelocityDeviation(v, true).cwiseAbs2();
  }
  mean_var /= trials;
  EXPECT_NEAR(std::sqrt(mean_var.x()), sigma, 0.05 * sigma);
  EXPECT_NEAR(std::sqrt(mean_var.y()), sigma, 0.05 * sigma);
  // Too few to tell.
  EXPECT_EQ(flowVelocityDeviation(std::deque<Eigen::Vector2d>(ramp.begin(), ramp.begin() + 2), true),
            Eigen::Vector2d::Zero());
  EXPECT_EQ(flowVelocityDeviation(std::deque<Eigen::Vector2d>(ramp.begin(), ramp.begin() + 1), false),
            Eigen::Vector2d::Zero());
}

}  // namespace
}  // namespace msvio
