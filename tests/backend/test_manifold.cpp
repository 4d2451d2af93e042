#include <random>

#include <ceres/manifold_test_utils.h>
#include <gtest/gtest.h>

#include "msvio/backend/manifold.h"
#include "msvio/core/so3.h"

namespace msvio {
namespace {

Eigen::Vector3d randVec(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  return scale * Eigen::Vector3d(u(rng), u(rng), u(rng));
}

Eigen::Vector4d randQuat(std::mt19937& rng) {
  const Eigen::Quaterniond q = expQuat(randVec(rng, 3.0));
  return q.coeffs();  // x, y, z, w
}

TEST(QuaternionManifold, CeresInvariantsHold) {
  std::mt19937 rng(1);
  using namespace ceres;  // NOLINT: EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD uses unqualified ceres names
  msvio::QuaternionManifold m;
  for (int i = 0; i < 60; ++i) {
    const Eigen::Vector4d x = randQuat(rng);
    const Eigen::Vector4d y = randQuat(rng);
    const Eigen::Vector3d delta = randVec(rng, i < 30 ? 0.5 : 2.0);
    ceres::Vector xv = x, yv = y, dv = delta;
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(m, xv, dv, yv, 1e-9);
  }
}

TEST(PoseManifold, CeresInvariantsHold) {
  std::mt19937 rng(2);
  using namespace ceres;  // NOLINT
  msvio::PoseManifold m;
  for (int i = 0; i < 60; ++i) {
    ceres::Vector x(7), y(7), d(6);
    x << randVec(rng, 5.0), randQuat(rng);
    y << randVec(rng, 5.0), randQuat(rng);
    d << randVec(rng, 1.0), randVec(rng, 1.0);
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(m, x, d, y, 1e-9);
  }
}

// The convention itself: Plus is a RIGHT perturbation q ⊗ Exp(δ), stored x, y, z, w (Eigen order).
TEST(QuaternionManifold, IsRightPerturbationInEigenOrder) {
  std::mt19937 rng(3);
  msvio::QuaternionManifold m;
  for (int i = 0; i < 50; ++i) {
    const Eigen::Quaterniond q = expQuat(randVec(rng, 3.0));
    const Eigen::Vector3d d = randVec(rng, 1.0);
    Eigen::Quaterniond out;
    ASSERT_TRUE(m.Plus(q.coeffs().data(), d.data(), out.coeffs().data()));
    const Eigen::Matrix3d expected = q.toRotationMatrix() * expSO3(d);
    EXPECT_LT((out.toRotationMatrix() - expected).norm(), 1e-12);
    const Eigen::Matrix3d left = expSO3(d) * q.toRotationMatrix();
    EXPECT_GT((out.toRotationMatrix() - left).norm(), 1e-3);  // not the left perturbation
  }
}

// J_ambient = J_t 4 P^T reproduces J_t through the PlusJacobian (the factors' convention).
TEST(QuaternionManifold, AmbientFromTangentRoundTrip) {
  std::mt19937 rng(4);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Quaterniond q = expQuat(randVec(rng, 3.0));
    const Eigen::Matrix<double, 5, 3> Jt = Eigen::Matrix<double, 5, 3>::Random();
    Eigen::Matrix<double, 5, 4, Eigen::RowMajor> Ja;
    ambientFromTangent<5>(Jt, q, Ja);
    const Eigen::Matrix<double, 4, 3> P = quaternionPlusJacobian(q);
    EXPECT_LT((Ja * P - Jt).norm(), 1e-14);
    EXPECT_LT((P.transpose() * P - 0.25 * Eigen::Matrix3d::Identity()).norm(), 1e-15);
  }
}

}  // namespace
}  // namespace msvio
