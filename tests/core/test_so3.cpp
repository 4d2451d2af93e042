#include <random>

#include <gtest/gtest.h>

#include "msvio/core/so3.h"
#include "msvio/core/pose.h"

namespace msvio {
namespace {

Eigen::Vector3d randomVec(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  return scale * Eigen::Vector3d(u(rng), u(rng), u(rng));
}

TEST(So3, ExpLogRoundTrip) {
  std::mt19937 rng(1);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d phi = randomVec(rng, i < 100 ? 1.7 : 1e-6);
    EXPECT_LT((logSO3(expSO3(phi)) - phi).norm(), 1e-10);
    EXPECT_LT((logQuat(expQuat(phi)) - phi).norm(), 1e-10);
    EXPECT_LT((expQuat(phi).toRotationMatrix() - expSO3(phi)).norm(), 1e-12);
  }
}

TEST(So3, LogNearPi) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, 3).normalized();
  const Eigen::Vector3d phi = (M_PI - 1e-7) * axis;
  EXPECT_LT((logSO3(expSO3(phi)) - phi).norm(), 1e-6);
}

TEST(So3, SkewVee) {
  const Eigen::Vector3d a(1, -2, 3), b(0.5, 4, -1);
  EXPECT_LT((skew(a) * b - a.cross(b)).norm(), 1e-15);
  EXPECT_LT((vee(skew(a)) - a).norm(), 1e-15);
}

// Exp(φ + δ) ≈ Exp(φ) Exp(J_r(φ) δ): check J_r by central differences of Log(Exp(φ)^T Exp(φ+δ)).
TEST(So3, RightJacobianMatchesNumeric) {
  std::mt19937 rng(2);
  for (int i = 0; i < 60; ++i) {
    const Eigen::Vector3d phi = randomVec(rng, i < 50 ? 2.0 : 1e-7);
    Eigen::Matrix3d numeric;
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d d = h * Eigen::Vector3d::Unit(k);
      const Eigen::Vector3d plus = logSO3(expSO3(phi).transpose() * expSO3(phi + d));
      const Eigen::Vector3d minus = logSO3(expSO3(phi).transpose() * expSO3(phi - d));
      numeric.col(k) = (plus - minus) / (2 * h);
    }
    EXPECT_LT((rightJacobian(phi) - numeric).norm(), 1e-7) << "phi=" << phi.transpose();
    EXPECT_LT((rightJacobianInverse(phi) * rightJacobian(phi) - Eigen::Matrix3d::Identity()).norm(), 1e-9);
    EXPECT_LT((leftJacobian(phi) - expSO3(phi) * rightJacobian(phi)).norm(), 1e-9);
  }
}

TEST(So3, QuaternionMultiplicationMatrices) {
  std::mt19937 rng(3);
  const Eigen::Quaterniond q = expQuat(randomVec(rng, 1.0));
  const Eigen::Quaterniond p = expQuat(randomVec(rng, 1.0));
  const Eigen::Quaterniond qp = q * p;
  const Eigen::Vector4d pv(p.w(), p.x(), p.y(), p.z());
  const Eigen::Vector4d qv(q.w(), q.x(), q.y(), q.z());
  const Eigen::Vector4d expected(qp.w(), qp.x(), qp.y(), qp.z());
  EXPECT_LT((quatLeftMatrix(q) * pv - expected).norm(), 1e-14);
  EXPECT_LT((quatRightMatrix(p) * qv - expected).norm(), 1e-14);
}

TEST(So3, YawAndLevel) {
  for (double yaw : {-3.0, -1.0, 0.0, 0.5, 3.1}) {
    EXPECT_NEAR(yawOf(rotZ(yaw)), yaw, 1e-12);
  }
  EXPECT_NEAR(wrapAngle(3 * M_PI), M_PI, 1e-12);
  EXPECT_NEAR(wrapAngle(-0.5), -0.5, 1e-15);
  // A tilted body measuring gravity: the level rotation maps the measured "up" to world z.
  const Eigen::Matrix3d R_wb = expSO3(Eigen::Vector3d(0.2, -0.1, 0.7));
  const Eigen::Vector3d g_b = R_wb.transpose() * Eigen::Vector3d(0, 0, -9.81);
  const Eigen::Matrix3d R = levelRotationFromGravity(g_b);
  EXPECT_LT((R * (-g_b.normalized()) - Eigen::Vector3d::UnitZ()).norm(), 1e-12);
  EXPECT_NEAR(yawOf(R), 0.0, 1e-12);
}

TEST(Pose, ComposeInverse) {
  std::mt19937 rng(4);
  const Pose a(expQuat(randomVec(rng, 1.0)), randomVec(rng, 3.0));
  const Pose b(expQuat(randomVec(rng, 1.0)), randomVec(rng, 3.0));
  const Pose id = a * a.inverse();
  EXPECT_LT(id.p.norm(), 1e-12);
  EXPECT_NEAR(std::abs(id.q.w()), 1.0, 1e-12);
  EXPECT_LT(((a * b).matrix() - a.matrix() * b.matrix()).norm(), 1e-12);
  EXPECT_LT((Pose::fromMatrix(a.matrix()).matrix() - a.matrix()).norm(), 1e-12);
}

}  // namespace
}  // namespace msvio
