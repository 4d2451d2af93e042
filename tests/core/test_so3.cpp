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

// The 4-DOF frame change turns about the vertical only, reproduces an exact turn + shift, and for
// an x-up body (EuRoC's IMU, pitch 67°) whose two attitudes also differ by a small tilt it still
// finds the turn — where the ZYX yaw difference is off by the tilt times ~tan(67°).
TEST(Pose, FourDofChangeTurnsAboutTheVerticalForAnyMounting) {
  std::mt19937 rng(8);
  const Eigen::Matrix3d x_up = expSO3(Eigen::Vector3d(0.0, -67.0 * M_PI / 180.0, 0.0));
  double worst_heading = 0.0, worst_zyx = 0.0;
  for (int trial = 0; trial < 50; ++trial) {
    const Pose from(Eigen::Quaterniond(expSO3(Eigen::Vector3d(0.0, 0.0, 3.0 * randomVec(rng, 1.0).x())) * x_up),
                    randomVec(rng, 3.0));
    const double psi = randomVec(rng, 2.0).x();
    const Eigen::Vector3d shift = randomVec(rng, 2.0);
    // Exact: to = (Rz(ψ), shift) ∘ from.
    const Pose T_true(Eigen::Quaterniond(rotZ(psi)), shift);
    const Pose exact = fourDofChange(T_true * from, from);
    EXPECT_LT((exact.matrix() - T_true.matrix()).norm(), 1e-9);
    // The turn is about z only, so the attitude's tilt (its body z in the world... any axis's
    // world z component) is kept.
    EXPECT_LT(((exact * from).R().row(2) - from.R().row(2)).norm(), 1e-12);
    // A 0.5° tilt difference on top of the turn (left-multiplied, about a horizontal axis).
    const Eigen::Vector3d axis(std::cos(psi + trial), std::sin(psi + trial), 0.0);
    const Pose to(Eigen::Quaterniond(expSO3(Eigen::Vector3d(0.5 * M_PI / 180.0 * axis)) * rotZ(psi) * from.R()),
                  shift);
    const double found = std::atan2(fourDofChange(to, from).R()(1, 0), fourDofChange(to, from).R()(0, 0));
    worst_heading = std::max(worst_heading, std::abs(wrapAngle(found - psi)));
    worst_zyx = std::max(worst_zyx, std::abs(wrapAngle(yawOf(to.R()) - yawOf(from.R()) - psi)));
  }
  EXPECT_LT(worst_heading, 0.005 * M_PI / 180.0);  // second order in the 0.5° tilt
  EXPECT_GT(worst_zyx, 0.5 * M_PI / 180.0);         // the ZYX difference: ~tan(67°) × 0.5°
}

}  // namespace
}  // namespace msvio
