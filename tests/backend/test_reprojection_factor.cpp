// ReprojectionFactor (thesis inverse depth, 3.131-3.142), its same-frame variant and the Cauchy
// loss (3.171).
#include <random>

#include <ceres/autodiff_cost_function.h>
#include <gtest/gtest.h>

#include "backend/jacobian_check.h"
#include "msvio/backend/factors/reprojection_factor.h"
#include "msvio/core/so3.h"

namespace msvio {
namespace {

using test::poseVec;
using test::randomPose;
using test::randVec;

// Autodiff oracle of (3.136)-(3.142).
struct ReprojectionTwin {
  Eigen::Vector3d h_i;
  Eigen::Vector2d z_j;
  Pose T_bci, T_bcj;
  Eigen::Matrix2d S;
  template <typename T>
  bool operator()(const T* pose_i, const T* pose_j, const T* rho, T* res) const {
    using V3 = Eigen::Matrix<T, 3, 1>;
    Eigen::Map<const V3> p_i(pose_i), p_j(pose_j);
    const Eigen::Quaternion<T> q_i = Eigen::Map<const Eigen::Quaternion<T>>(pose_i + 3).normalized();
    const Eigen::Quaternion<T> q_j = Eigen::Map<const Eigen::Quaternion<T>>(pose_j + 3).normalized();
    const V3 p_bi = T_bci.q.cast<T>() * (h_i.cast<T>() / rho[0]) + T_bci.p.cast<T>();
    const V3 p_w = q_i * p_bi + p_i;
    const V3 p_bj = q_j.conjugate() * (p_w - p_j);
    const V3 a = T_bcj.q.conjugate().cast<T>() * (p_bj - T_bcj.p.cast<T>());
    Eigen::Matrix<T, 2, 1> r(a.x() / a.z() - T(z_j.x()), a.y() / a.z() - T(z_j.y()));
    Eigen::Map<Eigen::Matrix<T, 2, 1>> out(res);
    out = S.cast<T>() * r;
    return true;
  }
};

TEST(ReprojectionFactor, JacobiansMatchAutodiffAndCentralDifferences) {
  std::mt19937 rng(17);
  const std::vector<BlockManifold> kinds = {BlockManifold::kPose, BlockManifold::kPose, BlockManifold::kEuclidean};
  const Eigen::Matrix2d S = normalizedPlaneSqrtInfo(1.0, 458.654, 457.296);
  int tested = 0;
  for (int trial = 0; trial < 80; ++trial) {
    // Camera looking along body x or z; anchor and observing cameras differ in half the trials.
    const Pose T_bc = randomPose(rng, 0.1, 0.3);
    const Pose T_bc2 = (trial % 2 == 0) ? T_bc : randomPose(rng, 0.1, 0.3);
    const Pose T_wi = randomPose(rng, 2.0, 3.0);
    const Pose T_wj(T_wi.q * expQuat(randVec(rng, 0.2)), T_wi.p + randVec(rng, 0.5));
    // A point in front of both cameras: 2-8 m ahead of camera i.
    std::uniform_real_distribution<double> depth(2.0, 8.0);
    const Eigen::Vector3d p_ci(0.3 * (rng() % 100) / 100.0 - 0.15, 0.2 * (rng() % 100) / 100.0 - 0.1, 1.0);
    const double d = depth(rng);
    const Eigen::Vector3d p_w = T_wi * (T_bc * (p_ci * d));
    const Eigen::Vector3d p_cj = (T_wj * T_bc2).inverse() * p_w;
    if (p_cj.z() < 0.5) continue;
    const Eigen::Vector2d h_i = p_ci.head<2>();
    const Eigen::Vector2d z_j = p_cj.head<2>() / p_cj.z() + Eigen::Vector2d(0.003, -0.002);  // ~1.4 px off
    ReprojectionFactor f(h_i, z_j, T_bc, T_bc2, S);
    const std::vector<std::vector<double>> x = {poseVec(T_wi), poseVec(T_wj), {1.0 / d}};

    Eigen::VectorXd r;
    std::vector<Eigen::MatrixXd> J;
    ASSERT_TRUE(test::analyticTangentJacobians(f, x, kinds, &r, &J));
    EXPECT_NEAR(r.norm(), (S * Eigen::Vector2d(0.003, -0.002)).norm(), 1e-9);  // only the injected offset
    ceres::AutoDiffCostFunction<ReprojectionTwin, 2, 7, 7, 1> ad(
        new ReprojectionTwin{Eigen::Vector3d(h_i.x(), h_i.y(), 1.0), z_j, T_bc, T_bc2, S});
    EXPECT_FACTOR_JACOBIANS(f, &ad, x, kinds) << "trial " << trial;
    ++tested;
  }
  EXPECT_GE(tested, 50);
}

TEST(ReprojectionFactorSameFrame, JacobianMatchesCentralDifferences) {
  std::mt19937 rng(19);
  const Eigen::Matrix2d S = normalizedPlaneSqrtInfo(1.0, 450.0, 450.0);
  for (int trial = 0; trial < 50; ++trial) {
    const Pose T_bc1 = randomPose(rng, 0.1, 0.1);
    const Pose T_bc2(T_bc1.q * expQuat(randVec(rng, 0.1)), T_bc1.p + Eigen::Vector3d(0.11, 0, 0) + randVec(rng, 0.01));
    const Eigen::Vector3d p_c1(0.1 * std::cos(trial), 0.1 * std::sin(trial), 1.0);
    const double d = 1.0 + 0.1 * trial;
    const Eigen::Vector3d p_c2 = T_bc2.inverse() * (T_bc1 * (p_c1 * d));
    ReprojectionFactorSameFrame f(p_c1.head<2>(), p_c2.head<2>() / p_c2.z(), T_bc1, T_bc2, S);
    const std::vector<std::vector<double>> x = {{1.0 / d * 1.1}};  // 10 % depth error
    Eigen::VectorXd r;
    std::vector<Eigen::MatrixXd> J;
    ASSERT_TRUE(test::analyticTangentJacobians(f, x, {BlockManifold::kEuclidean}, &r, &J));
    EXPECT_GT(r.norm(), 1e-3);  // the depth error is visible through the baseline
    EXPECT_FACTOR_JACOBIANS(f, nullptr, x, {BlockManifold::kEuclidean}, {1e-6, 0.0, 0.0, 1e-7});
    // At the true depth the residual vanishes.
    const std::vector<std::vector<double>> x_true = {{1.0 / d}};
    Eigen::VectorXd r0;
    ASSERT_TRUE(test::analyticTangentJacobians(f, x_true, {BlockManifold::kEuclidean}, &r0, &J));
    EXPECT_LT(r0.norm(), 1e-9);
  }
}

// The Cauchy loss of (3.171): ρ(s) = log(1 + s) at scale 1.
TEST(ReprojectionFactor, CauchyLossMatchesThesis) {
  std::unique_ptr<ceres::LossFunction> loss(makeReprojectionLoss(1.0));
  for (double s : {0.0, 0.5, 1.0, 10.0, 1000.0}) {
    double rho[3];
    loss->Evaluate(s, rho);
    EXPECT_NEAR(rho[0], std::log1p(s), 1e-12);
    EXPECT_NEAR(rho[1], 1.0 / (1.0 + s), 1e-12);
  }
}

}  // namespace
}  // namespace msvio
