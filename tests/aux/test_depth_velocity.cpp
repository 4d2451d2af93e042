// depthVelocity (aux/depth_velocity.h, thesis 7.3, 7.5): the translation solve exact on noiseless
// synthetic 3D-2D correspondences and unmoved by outliers; the residual's Jacobians (7.10),
// (7.14) and the velocity's against central differences; the covariance against the spread of
// noisy trials; the UKF's 3D velocity correction (7.47) against a linear Kalman filter.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <deque>
#include <random>

#include "msvio/aux/depth_velocity.h"
#include "msvio/aux/ukf.h"
#include "msvio/core/so3.h"

namespace msvio {
namespace {

// A forward-looking camera (z along the body's x), as the thesis' RealSense (Fig. 7.7).
const Pose kTic(Eigen::Quaterniond((Eigen::Matrix3d() << 0, 0, 1, -1, 0, 0, 0, -1, 0).finished()),
                Eigen::Vector3d(0.1, 0.01, -0.02));

struct Scene {
  FeatureFrame f0, f1;
  DepthGeometry g;
  Eigen::Vector3d p_true;  // p_{c1 c0}
  Eigen::Vector3d v_true;  // level-frame IMU velocity at frame 0
};

/// Two frames dt apart of n points at depths 0.8-4 m of a tilted, rotating, translating camera;
/// noise: normalized-plane σ of both frames' points; depth_coeff: σ_d = c d² of frame 0's depths.
Scene makeScene(std::mt19937& rng, int n, double noise, double depth_coeff = 0.0) {
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::normal_distribution<double> N(0.0, 1.0);
  Scene s;
  const double roll = 0.15 * U(rng), pitch = 0.15 * U(rng), yaw = M_PI * U(rng);
  const Eigen::Matrix3d R_wi0 = rotZ(yaw) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()).toRotationMatrix() *
                                Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Vector3d p_wi0(0.1, 0.2, 1.0 + 0.5 * U(rng));
  const Eigen::Vector3d w_i = 0.3 * Eigen::Vector3d(U(rng), U(rng), U(rng));
  const Eigen::Vector3d v_w(0.8 * U(rng), 0.8 * U(rng), 0.4 * U(rng));
  const double dt = 0.05;
  const Eigen::Matrix3d R_wi1 = R_wi0 * expSO3(Eigen::Vector3d(w_i * dt));
  const Eigen::Vector3d p_wi1 = p_wi0 + v_w * dt;
  const Eigen::Matrix3d R_wc0 = R_wi0 * kTic.R(), R_wc1 = R_wi1 * kTic.R();
  const Eigen::Vector3d c0 = p_wi0 + R_wi0 * kTic.p, c1 = p_wi1 + R_wi1 * kTic.p;
  s.f0.t_ns = 0;
  s.f1.t_ns = 50'000'000;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d X0 = Eigen::Vector3d(0.5 * U(rng), 0.4 * U(rng), 1.0) * (2.4 + 1.6 * U(rng));
    const Eigen::Vector3d X = c0 + R_wc0 * X0;
    const Eigen::Vector3d X1 = R_wc1.transpose() * (X - c1);
    FeatureObservation a, b;
    a.id = b.id = k;
    a.xn = X0.head<2>() / X0.z() + noise * Eigen::Vector2d(N(rng), N(rng));
    a.depth_m = X0.z() + depth_coeff * X0.z() * X0.z() * N(rng);
    b.xn = X1.head<2>() / X1.z() + noise * Eigen::Vector2d(N(rng), N(rng));
    s.f0.features.push_back(a);
    s.f1.features.push_back(b);
  }
  s.g.R_c1c0 = R_wc1.transpose() * R_wc0;
  s.g.dt_s = dt;
  s.g.T_ic = kTic;
  s.g.omega_i = w_i;
  s.g.roll = roll;
  s.g.pitch = pitch;
  s.p_true = R_wc1.transpose() * (c0 - c1);
  s.v_true = rotZ(-yaw) * v_w;
  return s;
}

TEST(DepthVelocity, ExactOnNoiselessCorrespondences) {
  std::mt19937 rng(21);
  for (int k = 0; k < 50; ++k) {
    const Scene s = makeScene(rng, 40, 0.0);
    const DepthVelocityResult r = depthVelocity(s.f0, s.f1, s.g, DepthVelocityOptions{});
    ASSERT_TRUE(r.velocity) << r.rejected;
    EXPECT_EQ(r.inliers, 40);
    EXPECT_LT((r.velocity->p - s.p_true).norm(), 1e-12) << "scene " << k;
    // The velocity: exact up to the lever arm's second order in ω Δt (4.33 at frame k−1's rate).
    EXPECT_LT((r.velocity->v_l - s.v_true).norm(), 2e-3) << "scene " << k;
  }
}

TEST(DepthVelocity, OutliersDoNotMoveTheSolution) {
  std::mt19937 rng(22);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int k = 0; k < 30; ++k) {
    Scene s = makeScene(rng, 40, 0.0);
    // 30 % of the tracks jumped (0.01-0.11 on the normalized plane, 5-50 px).
    for (int i = 0; i < 12; ++i) {
      const double a = M_PI * U(rng), m = 0.06 + 0.05 * U(rng);
      s.f1.features[static_cast<size_t>(3 * i)].xn += m * Eigen::Vector2d(std::cos(a), std::sin(a));
    }
    const DepthVelocityResult r = depthVelocity(s.f0, s.f1, s.g, DepthVelocityOptions{});
    ASSERT_TRUE(r.velocity) << r.rejected;
    EXPECT_EQ(r.inliers, 28) << "scene " << k;
    EXPECT_LT((r.velocity->p - s.p_true).norm(), 1e-12) << "scene " << k;
  }
}

// A wrong depth (a feature on an edge taking the background's) moves its frame-k point only by
// the translation's parallax, so a small one passes as an inlier; the large ones are rejected.
TEST(DepthVelocity, WrongDepthsAreRejectedOrHarmless) {
  std::mt19937 rng(28);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  DepthVelocityOptions loose;
  loose.inlier_threshold = 10.0;  // a plain weighted least-squares fit
  double worst = 0.0, ratio = 0.0, worst_clean = 0.0;
  const int scenes = 30;
  for (int k = 0; k < scenes; ++k) {
    Scene s = makeScene(rng, 40, 0.0005);
    const DepthVelocityResult c = depthVelocity(s.f0, s.f1, s.g, DepthVelocityOptions{});
    ASSERT_TRUE(c.velocity);
    worst_clean = std::max(worst_clean, (c.velocity->p - s.p_true).norm());
    for (int i = 0; i < 8; ++i) s.f0.features[static_cast<size_t>(5 * i)].depth_m *= 1.8 + 0.6 * U(rng);
    const DepthVelocityResult r = depthVelocity(s.f0, s.f1, s.g, DepthVelocityOptions{});
    const DepthVelocityResult l = depthVelocity(s.f0, s.f1, s.g, loose);
    ASSERT_TRUE(r.velocity && l.velocity) << r.rejected;
    const double e = (r.velocity->p - s.p_true).norm(), el = (l.velocity->p - s.p_true).norm();
    worst = std::max(worst, e);
    ratio += e / el / scenes;
  }
  std::printf("20 %% wrong depths: largest error %.2f mm (without them %.2f mm), mean ratio to the plain fit %.3f\n",
              worst * 1e3, worst_clean * 1e3, ratio);
  EXPECT_LT(worst, 2.5e-3);
  EXPECT_LT(ratio, 0.65);
}

TEST(DepthVelocity, ResidualJacobiansMatchCentralDifferences) {
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const double h = 1e-6;
  for (int k = 0; k < 50; ++k) {
    DepthCorrespondence c;
    c.h0 = Eigen::Vector3d(0.5 * U(rng), 0.4 * U(rng), 1.0);
    c.d0 = 2.0 + U(rng);
    c.x1 = Eigen::Vector2d(0.5 * U(rng), 0.4 * U(rng));
    const Eigen::Matrix3d R = expSO3(Eigen::Vector3d(0.2 * U(rng), 0.2 * U(rng), 0.2 * U(rng)));
    const Eigen::Vector3d p(0.1 * U(rng), 0.1 * U(rng), 0.1 * U(rng));
    Eigen::Matrix<double, 2, 3> Jp, Jt;
    (void)depthResidual(c, R, p, &Jp, &Jt);
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(i);
      const Eigen::Vector2d np = (depthResidual(c, R, p + e) - depthResidual(c, R, p - e)) / (2 * h);
      const Eigen::Vector2d nt =
          (depthResidual(c, R * expSO3(e), p) - depthResidual(c, R * expSO3(Eigen::Vector3d(-e)), p)) / (2 * h);
      EXPECT_LT((Jp.col(i) - np).norm(), 1e-7) << "sample " << k << " column " << i;
      EXPECT_LT((Jt.col(i) - nt).norm(), 1e-7) << "sample " << k << " column " << i;
    }
  }
}

TEST(DepthVelocity, VelocityJacobianMatchesCentralDifferences) {
  std::mt19937 rng(24);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const double h = 1e-6;
  for (int k = 0; k < 50; ++k) {
    const Scene s = makeScene(rng, 3, 0.0);
    const Eigen::Vector3d p(0.05 * U(rng), 0.05 * U(rng), 0.05 * U(rng));
    Eigen::Matrix3d J;
    (void)levelVelocityFromTranslation(p, s.g, &J);
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(i);
      const Eigen::Vector3d num =
          (levelVelocityFromTranslation(p + e, s.g) - levelVelocityFromTranslation(p - e, s.g)) / (2 * h);
      EXPECT_LT((J.col(i) - num).norm(), 1e-6 * (1.0 + num.norm())) << "sample " << k << " column " << i;
    }
  }
}

TEST(DepthVelocity, CovarianceMatchesTheSpreadOfNoisyTrials) {
  std::mt19937 rng(25);
  DepthVelocityOptions o;
  o.pixel_sigma = 0.0008;
  o.depth_noise_coeff = 0.004;
  o.rotation_sigma_rad = 0.0;
  double nees = 0.0;
  const int trials = 300;
  for (int k = 0; k < trials; ++k) {
    // Frame 0's points are noisy too, which the model does not count (it treats frame k's).
    const Scene s = makeScene(rng, 50, 0.0008 / std::sqrt(2.0), 0.004);
    const DepthVelocityResult r = depthVelocity(s.f0, s.f1, s.g, o);
    ASSERT_TRUE(r.velocity) << r.rejected;
    const Eigen::Vector3d e = r.velocity->p - s.p_true;
    nees += e.dot(r.velocity->cov_p.inverse() * e);
  }
  nees /= trials;
  std::printf("NEES %.3f (3 dof)\n", nees);
  EXPECT_GT(nees, 2.0);
  EXPECT_LT(nees, 4.0);
}

TEST(DepthVelocity, TooFewFeaturesWithDepth) {
  std::mt19937 rng(26);
  Scene s = makeScene(rng, 40, 0.0);
  for (size_t i = 0; i < 34; ++i) s.f0.features[i].depth_m = std::numeric_limits<double>::quiet_NaN();
  const DepthVelocityResult r = depthVelocity(s.f0, s.f1, s.g, DepthVelocityOptions{});
  EXPECT_FALSE(r.velocity);
  EXPECT_EQ(r.correspondences, 6);
  EXPECT_EQ(r.rejected, "too few features");
  // Degenerate: all at the same point (a rank-2 system) is not a crash.
  Scene d = makeScene(rng, 10, 0.0);
  for (auto& f : d.f0.features) f = d.f0.features[0];
  for (size_t i = 0; i < d.f0.features.size(); ++i) d.f0.features[i].id = static_cast<int64_t>(i);
  for (auto& f : d.f1.features) f.xn = d.f1.features[0].xn;
  EXPECT_FALSE(depthVelocity(d.f0, d.f1, d.g, DepthVelocityOptions{}).velocity);
}

TEST(DepthVelocity, DetrendedDeviationOfAllThreeAxes) {
  std::deque<Eigen::Vector3d> trend;
  for (int k = 0; k < 10; ++k) trend.emplace_back(0.1 * k, -0.2 * k, 0.05 * k);
  EXPECT_LT(depthVelocityDeviation(trend, true).norm(), 1e-12);
  EXPECT_GT(depthVelocityDeviation(trend, false).minCoeff(), 0.1);
}

// The UKF's 3D velocity correction (7.47)-(7.48) with the measurement model of depthVelocityPrediction,
// which is linear in x = [z, v, b_a]: the unscented update must equal the Kalman filter's.
TEST(DepthVelocity, UkfCorrectionEqualsTheKalmanFilter) {
  std::mt19937 rng(27);
  std::normal_distribution<double> N(0.0, 1.0);
  for (int k = 0; k < 20; ++k) {
    Eigen::VectorXd x(7);
    for (int i = 0; i < 7; ++i) x(i) = N(rng);
    Eigen::MatrixXd A(7, 7);
    for (int i = 0; i < 7; ++i)
      for (int j = 0; j < 7; ++j) A(i, j) = N(rng);
    const Eigen::MatrixXd P = A * A.transpose() / 7 + 0.1 * Eigen::MatrixXd::Identity(7, 7);
    const Eigen::Matrix3d Rl = expSO3(Eigen::Vector3d(0.1 * N(rng), 0.1 * N(rng), 0.0));
    const Eigen::Vector3d acc(0.3 * N(rng), 0.3 * N(rng), 9.81 + 0.3 * N(rng));
    const double half_dt = 0.025, g = 9.81;
    Eigen::Matrix3d Rm;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) Rm(i, j) = N(rng);
    const Eigen::MatrixXd R = Rm * Rm.transpose() / 3 + 0.05 * Eigen::Matrix3d::Identity();
    const Eigen::VectorXd z = Eigen::Vector3d(N(rng), N(rng), N(rng));
    UnscentedKalmanFilter ukf;
    ukf.reset(x, P);
    ASSERT_TRUE(ukf.update(
        [&](const Eigen::VectorXd& s) { return Eigen::VectorXd(depthVelocityPrediction(s, Rl, acc, g, half_dt)); }, z,
        R));
    // h(x) = H x + c with H = [0, I, ½Δt Rl], c = −½Δt (Rl â − g e3).
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(3, 7);
    H.block<3, 3>(0, 1).setIdentity();
    H.block<3, 3>(0, 4) = half_dt * Rl;
    const Eigen::Vector3d c = -half_dt * (Rl * acc - g * Eigen::Vector3d::UnitZ());
    EXPECT_LT((depthVelocityPrediction(x, Rl, acc, g, half_dt) - (H * x + c)).norm(), 1e-12);
    const Eigen::MatrixXd S = H * P * H.transpose() + R;
    const Eigen::MatrixXd K = P * H.transpose() * S.inverse();
    const Eigen::VectorXd xk = x + K * (z - H * x - c);
    const Eigen::MatrixXd Pk = P - K * S * K.transpose();
    EXPECT_LT((ukf.mean() - xk).norm(), 1e-9 * (1.0 + xk.norm())) << k;
    EXPECT_LT((ukf.covariance() - Pk).norm(), 1e-9 * (1.0 + Pk.norm())) << k;
  }
}

}  // namespace
}  // namespace msvio
