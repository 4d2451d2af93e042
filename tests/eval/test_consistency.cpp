#include "msvio/eval/consistency.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "msvio/core/so3.h"
#include "msvio/eval/evaluate.h"
#include "msvio/eval/synthetic.h"

namespace msvio::eval {
namespace {

using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

TEST(Consistency, EulerJacobianMatchesCentralDifferences) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 100; ++k) {
    // Random attitude with pitch inside ±80° (W is singular at ±90°).
    const Eigen::Vector3d e(M_PI * u(rng), 1.4 * u(rng), M_PI * u(rng));
    const Eigen::Matrix3d R = rotZ(e(2)) * Eigen::AngleAxisd(e(1), Eigen::Vector3d::UnitY()).toRotationMatrix() *
                              Eigen::AngleAxisd(e(0), Eigen::Vector3d::UnitX()).toRotationMatrix();
    EXPECT_LT((eulerZyx(R) - e).norm(), 1e-9);
    const Eigen::Matrix3d W = eulerZyxJacobian(R);
    Eigen::Matrix3d num;
    const double h = 1e-6;
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector3d d = h * Eigen::Vector3d::Unit(j);
      const Eigen::Vector3d ep = eulerZyx(R * expSO3(d));
      const Eigen::Vector3d em = eulerZyx(R * expSO3(Eigen::Vector3d(-d)));
      for (int i = 0; i < 3; ++i) num(i, j) = wrapAngle(ep(i) - em(i)) / (2 * h);
    }
    EXPECT_LT((W - num).norm(), 1e-6 * std::max(1.0, W.norm())) << "state " << k << "\n" << W << "\n" << num;
  }
}

/// Random SPD 6x6 covariance with std devs ~ [cm, mrad] and correlations.
Mat6 randomCovariance(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Mat6 A;
  for (int i = 0; i < 36; ++i) A.data()[i] = n(rng);
  Mat6 S = A * A.transpose() / 6.0 + 0.2 * Mat6::Identity();
  Vec6 scale;
  scale << 0.02, 0.03, 0.01, 0.004, 0.003, 0.01;
  return scale.asDiagonal() * S * scale.asDiagonal();
}

/// The truth with an error e = [p_gt − p, Log(Rᵀ R_gt)] drawn from N(0, S).
Pose drawEstimate(const Pose& truth, const Mat6& S, std::mt19937_64& rng, std::normal_distribution<double>& n) {
  const Eigen::LLT<Mat6> llt(S);
  Vec6 z;
  for (int i = 0; i < 6; ++i) z(i) = n(rng);
  const Vec6 e = llt.matrixL() * z;
  Pose p;
  p.p = truth.p - e.head<3>();
  p.q = (truth.q * expQuat(Eigen::Vector3d(-e.tail<3>()))).normalized();
  return p;
}

/// Ground truth plus errors drawn from the stated covariance: NEES must average its DOF.
TEST(Consistency, NeesOfConsistentEstimateMatchesDof) {
  std::mt19937_64 rng(99);
  std::normal_distribution<double> n(0.0, 1.0);
  io::GroundTruth g;
  g.poses = roomFlightTrajectory(40.0, 100.0, 0);
  Trajectory est;
  io::CovarianceSeries cov;
  for (const auto& s : g.poses) {
    const Mat6 S = randomCovariance(rng);
    est.push_back({s.t_ns, drawEstimate(s.pose, S, rng, n)});
    cov.push_back({s.t_ns, S});
  }
  EvalOptions opt;
  opt.alignment.method = "none";
  Result<EvaluationResult> r = evaluateTrajectory(est, g, &cov, opt);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_TRUE(r->consistency.has_value());
  const ConsistencyResult& c = *r->consistency;
  EXPECT_EQ(c.matched, g.poses.size());
  EXPECT_EQ(c.unmatched, 0u);
  // N = 4001 samples: std of the mean NEES is sqrt(2 dof / N); tolerance 4 sigma.
  const double N = static_cast<double>(c.matched);
  EXPECT_NEAR(c.position.mean, 3.0, 4 * std::sqrt(6.0 / N));
  EXPECT_NEAR(c.rotation.mean, 3.0, 4 * std::sqrt(6.0 / N));
  EXPECT_NEAR(c.yaw.mean, 1.0, 4 * std::sqrt(2.0 / N));
  EXPECT_NEAR(c.tilt.mean, 2.0, 4 * std::sqrt(4.0 / N));
  EXPECT_NEAR(c.tilt.fraction_inside, 0.95, 0.015);
  EXPECT_NEAR(c.pose.mean, 6.0, 4 * std::sqrt(12.0 / N));
  EXPECT_NEAR(c.position.fraction_inside, 0.95, 0.015);
  EXPECT_NEAR(c.yaw.fraction_inside, 0.95, 0.015);
  EXPECT_GT(c.position.mean, c.position.mean_lower - 4 * std::sqrt(6.0 / N));
  EXPECT_NEAR(c.position.bound, 7.814727903251178, 1e-9);
  // The same estimate with covariances 4x too small is flagged (NEES ≈ 4 dof).
  for (auto& s : cov) s.cov /= 4.0;
  Result<EvaluationResult> over = evaluateTrajectory(est, g, &cov, opt);
  ASSERT_TRUE(over.ok());
  EXPECT_NEAR(over->consistency->position.mean, 12.0, 1.0);
  EXPECT_NEAR(over->consistency->tilt.mean, 8.0, 1.0);
  EXPECT_LT(over->consistency->position.fraction_inside, 0.7);
}

/// H.15: a covariance stated in the estimate's (yawed) frame must be rotated by the alignment.
TEST(Consistency, CovarianceAlignmentWithYawedFrame) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  io::GroundTruth g;
  g.poses = roomFlightTrajectory(60.0, 50.0, 0);
  const double yaw = 1.1;
  const Pose T_eg(Eigen::Quaterniond(rotZ(yaw)), Eigen::Vector3d(3, -2, 0.5));
  const Eigen::Vector3d sigma_gt(0.04, 0.005, 0.002);  // strongly anisotropic in the gt frame
  Trajectory est;
  io::CovarianceSeries cov;
  for (const auto& s : g.poses) {
    Pose p = s.pose;
    p.p += sigma_gt.cwiseProduct(Eigen::Vector3d(n(rng), n(rng), n(rng)));
    est.push_back({s.t_ns, T_eg * p});
    io::StampedCovariance c;
    c.t_ns = s.t_ns;
    c.cov.topLeftCorner<3, 3>() = T_eg.R() * Eigen::Matrix3d(sigma_gt.cwiseAbs2().asDiagonal()) * T_eg.R().transpose();
    c.cov.bottomRightCorner<3, 3>() = 1e-6 * Eigen::Matrix3d::Identity();
    cov.push_back(c);
  }
  EvalOptions opt;
  opt.alignment.method = "4dof";
  Result<EvaluationResult> r = evaluateTrajectory(est, g, &cov, opt);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_NEAR(wrapAngle(r->alignment.yaw + yaw), 0.0, 1e-3);
  EXPECT_NEAR(r->consistency->position.mean, 3.0, 0.25);
  EXPECT_NEAR(r->consistency->sigma_position[0](0), 0.04, 1e-4);
  // Without the rotation (H.15 skipped) the NEES is far off: the test can fail.
  Alignment no_rot = r->alignment;
  no_rot.R.setIdentity();
  const Mat6 wrong = alignCovariance(cov[0].cov, no_rot);
  EXPECT_GT(std::fabs(wrong(0, 0) - 0.04 * 0.04), 1e-4);
  // Position-only ground truth: position NEES only.
  g.has_rotation = false;
  r = evaluateTrajectory(est, g, &cov, opt);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->consistency->yaw.count, 0u);
  EXPECT_GT(r->consistency->position.count, 0u);
}

TEST(Consistency, UnmatchedStampsAreCountedOrAnError) {
  io::GroundTruth g;
  g.poses = roomFlightTrajectory(5.0, 20.0, 0);
  io::CovarianceSeries cov;
  for (std::size_t i = 0; i < g.poses.size(); i += 2) {
    cov.push_back({g.poses[i].t_ns, Mat6::Identity() * 1e-4});
  }
  EvalOptions opt;
  opt.alignment.method = "none";
  Result<EvaluationResult> r = evaluateTrajectory(g.poses, g, &cov, opt);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->consistency->matched, cov.size());
  EXPECT_EQ(r->consistency->unmatched, g.poses.size() - cov.size());
  EXPECT_NEAR(r->consistency->position.mean, 0.0, 1e-12);  // perfect estimate
  for (auto& c : cov) c.t_ns += 1'000'000;  // 1 ms off: nothing matches
  EXPECT_FALSE(evaluateTrajectory(g.poses, g, &cov, opt).ok());
}

TEST(Consistency, HeadingAndTiltSplitAboutGravityForAnyImuMounting) {
  // headingTiltBasis: an orthonormal basis whose first row is the world vertical in the body.
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int k = 0; k < 50; ++k) {
    const Eigen::Matrix3d R = expSO3(Eigen::Vector3d(3.0 * u(rng), 3.0 * u(rng), 3.0 * u(rng)));
    const Eigen::Matrix3d B = headingTiltBasis(R);
    EXPECT_LT((B * B.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    // A pure heading change about the world vertical is all row 0: R Exp(ψ u) = Rz(ψ) R.
    const Eigen::Vector3d e = logSO3(Eigen::Matrix3d(R.transpose() * rotZ(0.01) * R));
    EXPECT_NEAR((B * e)(0), 0.01, 1e-12);
    EXPECT_LT((B * e).tail<2>().norm(), 1e-12);
  }
  // EuRoC-like IMU mounted x-up, tilted 23° (pitch ≈ 67°: ZYX Euler yaw mixes tilt in), flying the
  // room trajectory; errors drawn from the stated covariance: yaw 1 and tilt 2 on average.
  std::mt19937_64 rng2(7);
  std::normal_distribution<double> n(0.0, 1.0);
  io::GroundTruth g;
  g.poses = roomFlightTrajectory(40.0, 100.0, 0);
  const Eigen::Matrix3d R_bi = Eigen::AngleAxisd(-0.5 * M_PI + 0.4, Eigen::Vector3d::UnitY()).toRotationMatrix();
  Trajectory est;
  io::CovarianceSeries cov;
  for (auto& s : g.poses) {
    s.pose.q = Eigen::Quaterniond(s.pose.R() * R_bi).normalized();
    Mat6 S = Mat6::Zero();
    S.topLeftCorner<3, 3>() = 1e-4 * Eigen::Matrix3d::Identity();
    const Eigen::Vector3d sd(0.002, 0.004, 0.001);  // [rad] body axes
    S.bottomRightCorner<3, 3>() = sd.cwiseAbs2().asDiagonal();
    est.push_back({s.t_ns, drawEstimate(s.pose, S, rng2, n)});
    cov.push_back({s.t_ns, S});
  }
  EvalOptions opt;
  opt.alignment.method = "none";
  Result<EvaluationResult> r = evaluateTrajectory(est, g, &cov, opt);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const ConsistencyResult& c = *r->consistency;
  const double N = static_cast<double>(c.matched);
  EXPECT_NEAR(c.yaw.mean, 1.0, 4 * std::sqrt(2.0 / N));
  EXPECT_NEAR(c.tilt.mean, 2.0, 4 * std::sqrt(4.0 / N));
  EXPECT_NEAR(c.rotation.mean, 3.0, 4 * std::sqrt(6.0 / N));
  // A tilted reference frame (0.3° about world y, as a motion-capture frame may be) is tilt, not
  // heading: it leaves the yaw NEES alone and shows in the tilt.
  const Eigen::Matrix3d R_tilt = Eigen::AngleAxisd(0.3 * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  Trajectory tilted = est;
  for (auto& s : tilted) s.pose.q = Eigen::Quaterniond(R_tilt * s.pose.R()).normalized();
  r = evaluateTrajectory(tilted, g, &cov, opt);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->consistency->yaw.mean, 1.0, 4 * std::sqrt(2.0 / N));
  EXPECT_GT(r->consistency->tilt.mean, 5.0);  // 9.1: the 5.2 mrad tilt against σ 1-4 mrad
}

}  // namespace
}  // namespace msvio::eval
