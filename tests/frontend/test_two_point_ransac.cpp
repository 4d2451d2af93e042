// Gyro-aided 2-point RANSAC (3.1.3, eq. 3.1-3.5) on synthetic correspondences with known
// rotation and translation, and the gyro integration of eq. 3.2.

#include <cmath>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>

#include "msvio/core/so3.h"
#include "msvio/frontend/two_point_ransac.h"

namespace msvio {
namespace {

constexpr double kF = 458.0;  // [px] focal length used to express thresholds and noise

struct Scene {
  std::vector<Eigen::Vector2d> xk, xk1;
  std::vector<bool> outlier;
  Eigen::Matrix3d R_kk1;
  Eigen::Vector3d t;  ///< p_{c_k c_{k+1}}
};

/// Points 2-10 m in front of camera k, seen by camera k+1 at R_kk1, t; pixel noise `noise_px`;
/// `n_out` correspondences replaced by a random displacement of 4-30 px.
Scene makeScene(std::mt19937& rng, int n, int n_out, double noise_px, const Eigen::Vector3d& t) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  Scene s;
  s.R_kk1 = expSO3(Eigen::Vector3d(0.05 * u(rng), 0.05 * u(rng), 0.05 * u(rng)));
  s.t = t;
  while (static_cast<int>(s.xk.size()) < n) {
    const double z = 2.0 + 8.0 * (0.5 + 0.5 * u(rng));
    const Eigen::Vector3d P(0.6 * z * u(rng), 0.4 * z * u(rng), z);   // in frame k
    const Eigen::Vector3d P1 = s.R_kk1.transpose() * (P - s.t);        // in frame k+1
    if (P1.z() < 0.5) continue;
    Eigen::Vector2d a = P.head<2>() / P.z(), b = P1.head<2>() / P1.z();
    a += Eigen::Vector2d(g(rng), g(rng)) * noise_px / kF;
    b += Eigen::Vector2d(g(rng), g(rng)) * noise_px / kF;
    s.xk.push_back(a);
    s.xk1.push_back(b);
    s.outlier.push_back(false);
  }
  for (int i = 0; i < n_out; ++i) {
    const int k = (i * 7919) % n;  // spread the outliers
    const double r = (4.0 + 26.0 * (0.5 + 0.5 * u(rng))) / kF, a = M_PI * u(rng);
    s.xk1[k] += r * Eigen::Vector2d(std::cos(a), std::sin(a));
    s.outlier[k] = true;
  }
  return s;
}

TEST(TwoPointRansac, RecoversTranslationAndFlagsOutliers) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  TwoPointRansacOptions o;
  o.threshold_rad = 1.0 / kF;
  o.cheirality_min_parallax_rad = 5.0 / kF;
  double worst_angle_deg = 0.0, sum_angle_deg = 0.0;
  int missed_gross = 0, gross = 0, false_rejects = 0, inliers_total = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const Eigen::Vector3d t = Eigen::Vector3d(u(rng), 0.5 * u(rng), u(rng)).normalized() * 0.1;
    const Scene s = makeScene(rng, 150, 30, 0.3, t);
    const auto res = twoPointRansac(s.xk, s.xk1, s.R_kk1, o);
    ASSERT_TRUE(res.ok()) << res.status().message();
    ASSERT_TRUE(res->translation_observable);
    const double angle = std::acos(std::clamp(res->t_dir.dot(t.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
    worst_angle_deg = std::max(worst_angle_deg, angle);
    sum_angle_deg += angle;
    for (size_t i = 0; i < s.xk.size(); ++i) {
      if (s.outlier[i]) {
        // An outlier displaced along its epipolar line is indistinguishable in two views;
        // count only those that leave the epipolar plane by more than 3 thresholds.
        const Eigen::Vector3d uk(s.xk[i].x(), s.xk[i].y(), 1.0), uk1(s.xk1[i].x(), s.xk1[i].y(), 1.0);
        if (twoPointSampsonError(uk, uk1, s.R_kk1, t) > 3.0 * o.threshold_rad) {
          ++gross;
          missed_gross += res->inlier[i] ? 1 : 0;
        }
      } else {
        ++inliers_total;
        false_rejects += res->inlier[i] ? 0 : 1;
      }
    }
  }
  std::printf("[2pt] translation-direction error mean %.3f deg, worst %.3f deg; gross outliers missed %d / %d, "
              "inliers rejected %d / %d\n", sum_angle_deg / 60.0, worst_angle_deg, missed_gross, gross, false_rejects,
              inliers_total);
  // Signed direction (cheirality fixes t̂, not just its line). 0.3 px noise, ~7 px parallax,
  // a 70x50 degree field of view: a few degrees is the noise floor of the forward component.
  EXPECT_LT(sum_angle_deg / 60.0, 1.5);
  EXPECT_LT(worst_angle_deg, 5.0);
  EXPECT_GT(gross, 1000);
  // The few misses sit within ~1 px of the epipolar plane of the (2-3 degree off) estimate.
  EXPECT_LE(missed_gross, gross / 200);
  EXPECT_LT(false_rejects, inliers_total / 100);  // < 1 % of the true inliers
}

TEST(TwoPointRansac, ExactDataGivesExactDirection) {
  std::mt19937 rng(3);
  const Eigen::Vector3d t(0.03, -0.02, 0.1);
  const Scene s = makeScene(rng, 40, 0, 0.0, t);
  const auto res = twoPointRansac(s.xk, s.xk1, s.R_kk1, TwoPointRansacOptions());
  ASSERT_TRUE(res.ok());
  EXPECT_EQ(res->num_inliers, 40);
  EXPECT_NEAR((res->t_dir - t.normalized()).norm(), 0.0, 1e-9);
}

TEST(TwoPointRansac, StaticAndPureRotationRejectNothing) {
  std::mt19937 rng(5);
  TwoPointRansacOptions o;
  int rejected = 0;
  for (int trial = 0; trial < 50; ++trial) {
    // Zero translation: every correspondence only rotates (plus 0.2 px noise, about twice what
    // LK shows on the static EuRoC frames).
    const Scene s = makeScene(rng, 150, 0, 0.2, Eigen::Vector3d::Zero());
    const auto res = twoPointRansac(s.xk, s.xk1, s.R_kk1, o);
    ASSERT_TRUE(res.ok());
    rejected += 150 - res->num_inliers;
    EXPECT_LT(res->median_parallax_rad, 1.0 / kF);
  }
  EXPECT_LE(rejected, 3) << "of 7500 static correspondences";
}

TEST(TwoPointRansac, StaticSceneFlagsASingleMovingPoint) {
  std::mt19937 rng(8);
  Scene s = makeScene(rng, 100, 0, 0.2, Eigen::Vector3d::Zero());
  s.xk1[17] += Eigen::Vector2d(6.0, -3.0) / kF;  // a moving object / wrong match
  const auto res = twoPointRansac(s.xk, s.xk1, s.R_kk1, TwoPointRansacOptions());
  ASSERT_TRUE(res.ok());
  EXPECT_FALSE(res->inlier[17]);
  EXPECT_EQ(res->num_inliers, 99);
}

TEST(TwoPointRansac, DeterministicForAFixedSeed) {
  std::mt19937 rng(21);
  const Scene s = makeScene(rng, 150, 40, 0.5, Eigen::Vector3d(0.1, 0.0, 0.05));
  TwoPointRansacOptions o;
  const auto a = twoPointRansac(s.xk, s.xk1, s.R_kk1, o);
  const auto b = twoPointRansac(s.xk, s.xk1, s.R_kk1, o);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->inlier, b->inlier);
  EXPECT_EQ(a->t_dir.x(), b->t_dir.x());
  EXPECT_EQ(a->t_dir.z(), b->t_dir.z());
  EXPECT_EQ(a->iterations, b->iterations);
}

TEST(TwoPointRansac, BadInput) {
  const std::vector<Eigen::Vector2d> a(3, Eigen::Vector2d::Zero()), b(2, Eigen::Vector2d::Zero());
  EXPECT_FALSE(twoPointRansac(a, b, Eigen::Matrix3d::Identity(), {}).ok());
  std::vector<Eigen::Vector2d> c(3, Eigen::Vector2d::Zero());
  c[1].x() = std::nan("");
  const auto r = twoPointRansac(a, c, Eigen::Matrix3d::Identity(), {});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("correspondence 1"), std::string::npos);
  const auto one = twoPointRansac({Eigen::Vector2d(0.1, 0.2)}, {Eigen::Vector2d(0.3, 0.2)}, Eigen::Matrix3d::Identity(), {});
  ASSERT_TRUE(one.ok());
  EXPECT_EQ(one->num_inliers, 1);
}

TEST(TwoPointRansac, SampsonErrorIsTheDistanceToTheEpipolarPlane) {
  // Moving the k+1 observation by d perpendicular to the epipolar plane changes the error by
  // ~d / sqrt(2) (Sampson splits the correction between the two views when both bearings are
  // perpendicular to t).
  const Eigen::Vector3d t = Eigen::Vector3d::UnitX();
  const Eigen::Vector3d uk(0.0, 0.0, 1.0);
  const double d = 1e-3;
  const Eigen::Vector3d uk1(0.0, d, 1.0);  // plane of t and uk is y = 0
  EXPECT_NEAR(twoPointSampsonError(uk, uk1, Eigen::Matrix3d::Identity(), t), d / std::sqrt(2.0), 1e-8);
  EXPECT_NEAR(twoPointSampsonError(uk, Eigen::Vector3d(0.3, 0.0, 1.0), Eigen::Matrix3d::Identity(), t), 0.0, 1e-15);
}

TEST(IntegrateGyro, ConstantRateMatchesExponential) {
  // eq. 3.2 with samples every 5 ms: first-order per step, so the error is O(dt^2) per step.
  std::vector<ImuSample> imu;
  const Eigen::Vector3d w(0.3, -0.5, 1.1);  // [rad/s]
  const Eigen::Vector3d bias(0.01, 0.02, -0.03);
  for (int i = 0; i <= 40; ++i) {
    ImuSample s;
    s.t_ns = 1'000'000'000 + i * 5'000'000;
    s.gyro = w + bias;
    imu.push_back(s);
  }
  const Timestamp t0 = 1'000'000'000 + 2'500'000, t1 = 1'000'000'000 + 150'000'000;  // off-sample start
  const auto q = integrateGyro(imu, t0, t1, bias);
  ASSERT_TRUE(q.ok()) << q.status().message();
  const Eigen::Quaterniond ref = expQuat(Eigen::Vector3d(w * toSec(t1 - t0)));
  EXPECT_LT(q->angularDistance(ref), 1e-4);
  EXPECT_GT(q->angularDistance(Eigen::Quaterniond::Identity()), 0.15);

  // Camera rotation (eq. 3.1) is the body rotation seen in camera axes.
  const Eigen::Matrix3d R_bc = expSO3(Eigen::Vector3d(0.3, -1.2, 2.0));
  const Eigen::Matrix3d R_cc = cameraRelativeRotation(R_bc, *q);
  EXPECT_NEAR((logSO3(R_cc) - R_bc.transpose() * logQuat(*q)).norm(), 0.0, 1e-12);

  EXPECT_FALSE(integrateGyro(imu, t1, t0).ok());
  EXPECT_FALSE(integrateGyro(imu, t0, 1'000'000'000 + 400'000'000).ok());  // beyond the samples
  EXPECT_TRUE(integrateGyro(imu, t0, t0).ok());
}

}  // namespace
TEST(IntegrateGyro, HeldPastTheNewestSampleWithIntrinsics) {
  // integrateGyroHeld: the front-end's prediction and the trails' derotation share it.
  std::vector<ImuSample> imu;
  const Eigen::Vector3d w(0.4, 0.9, -0.6);  // [rad/s]
  const Eigen::Vector3d bias(-0.02, 0.01, 0.03);
  Eigen::Matrix3d L_w;  // App. B.3: 1-2 % scale, small misalignment
  L_w << 1.01, 0.004, 0.0, 0.0, 0.99, -0.003, 0.002, 0.0, 1.02;
  const Eigen::Vector3d raw = L_w.inverse() * w + bias;  // L_w (raw − b) = w
  for (int i = 0; i <= 20; ++i) {
    ImuSample s;
    s.t_ns = 1'000'000'000 + i * 5'000'000;
    s.gyro = raw;
    imu.push_back(s);
  }
  const Timestamp t0 = 1'000'000'000 + 1'000'000, newest = imu.back().t_ns;
  // Covered: the same as integrateGyro (identity intrinsics bit for bit, as the front-end had).
  const auto covered = integrateGyroHeld(imu, t0, newest, bias);
  const auto direct = integrateGyro(imu, t0, newest, bias);
  ASSERT_TRUE(covered && direct.ok());
  EXPECT_EQ(covered->coeffs(), direct->coeffs());
  // 30 ms past the newest sample: held at its rate, so the rotation is still exp(w Δt) with the
  // intrinsics applied (without them it would be off by their ~2 %).
  const Timestamp t1 = newest + 30'000'000;
  GyroIntegration how;
  how.L_w = L_w;
  const auto held = integrateGyroHeld(imu, t0, t1, bias, how);
  ASSERT_TRUE(held);
  const Eigen::Quaterniond ref = expQuat(Eigen::Vector3d(w * toSec(t1 - t0)));
  EXPECT_LT(held->angularDistance(ref), 1e-4);
  const auto no_intrinsics = integrateGyroHeld(imu, t0, t1, bias);
  EXPECT_GT(no_intrinsics->angularDistance(ref), 1e-3);
  // Both stamps past the newest sample: the whole interval held.
  const auto both_after = integrateGyroHeld(imu, newest + 5'000'000, newest + 25'000'000, bias, how);
  ASSERT_TRUE(both_after);
  EXPECT_LT(both_after->angularDistance(expQuat(Eigen::Vector3d(w * 0.020))), 1e-12);
  // Unknown: too far past the newest sample, before the first, reversed.
  EXPECT_FALSE(integrateGyroHeld(imu, t0, newest + how.max_hold_ns + 1, bias));
  EXPECT_TRUE(integrateGyroHeld(imu, t0, newest + how.max_hold_ns, bias));
  EXPECT_FALSE(integrateGyroHeld(imu, imu.front().t_ns - 1, newest, bias));
  EXPECT_FALSE(integrateGyroHeld(imu, newest, t0, bias));
  EXPECT_FALSE(integrateGyroHeld({}, t0, t0, bias));
  EXPECT_EQ(integrateGyroHeld(imu, t0, t0, bias)->coeffs(), Eigen::Quaterniond::Identity().coeffs());
}

TEST(IntegrateGyro, MidpointFollowsAChangingRate) {
  // A rate growing linearly about a fixed axis, ω(t) = (w0 + w1 t) a: the rotation is
  // exp(a (w0 τ + ½ w1 τ²)). The midpoint rule is exact for it up to the first-order quaternion
  // step; eq. 3.2 as written (the rate at each interval's end) leads by half a sample period.
  const Eigen::Vector3d axis = Eigen::Vector3d(0.2, -0.5, 1.0).normalized();
  const double w0 = 0.5, w1 = 20.0;  // [rad/s], [rad/s²]
  std::vector<ImuSample> imu;
  for (int i = 0; i <= 20; ++i) {
    ImuSample s;
    s.t_ns = i * 5'000'000;
    s.gyro = (w0 + w1 * toSec(s.t_ns)) * axis;
    imu.push_back(s);
  }
  const Timestamp t0 = 1'200'000, t1 = 68'000'000;  // off-sample ends, a 67 ms bracket
  auto angle = [&](Timestamp t) { return w0 * toSec(t) + 0.5 * w1 * toSec(t) * toSec(t); };
  const Eigen::Quaterniond truth = expQuat(Eigen::Vector3d(axis * (angle(t1) - angle(t0))));
  GyroIntegration midpoint;
  midpoint.midpoint = true;
  const auto mid = integrateGyro(imu, t0, t1, Eigen::Vector3d::Zero(), midpoint);
  const auto euler = integrateGyro(imu, t0, t1);
  ASSERT_TRUE(mid.ok() && euler.ok());
  std::printf("67 ms at 0.5-1.9 rad/s: midpoint error %.2e rad, Euler (eq. 3.2) %.2e rad\n",
              mid->angularDistance(truth), euler->angularDistance(truth));
  EXPECT_LT(mid->angularDistance(truth), 1e-6);
  EXPECT_GT(euler->angularDistance(truth), 1e-4);  // ≈ w1 · 2.5 ms · 67 ms
}

}  // namespace msvio
