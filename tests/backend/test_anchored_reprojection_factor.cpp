// AnchoredReprojectionFactor and AnchorObservationFactor (the anchored-bearing landmark).
#include <random>

#include <ceres/autodiff_cost_function.h>
#include <gtest/gtest.h>

#include "backend/jacobian_check.h"
#include "msvio/backend/factors/anchored_reprojection_factor.h"
#include "msvio/backend/factors/reprojection_factor.h"
#include "msvio/core/so3.h"

namespace msvio {
namespace {

using test::poseVec;
using test::randomPose;
using test::randVec;

// Autodiff oracle of the anchored-bearing landmark: p_ci = [x, y, 1] / ρ, then (3.137)-(3.142).
struct AnchoredTwin {
  Eigen::Vector2d z_j;
  Pose T_bci, T_bcj;
  Eigen::Matrix2d S;
  template <typename T>
  bool operator()(const T* pose_i, const T* pose_j, const T* lm, T* res) const {
    const T rho = lm[2];
    using V3 = Eigen::Matrix<T, 3, 1>;
    Eigen::Map<const V3> p_i(pose_i), p_j(pose_j);
    const Eigen::Quaternion<T> q_i = Eigen::Map<const Eigen::Quaternion<T>>(pose_i + 3).normalized();
    const Eigen::Quaternion<T> q_j = Eigen::Map<const Eigen::Quaternion<T>>(pose_j + 3).normalized();
    const V3 p_ci(lm[0] / rho, lm[1] / rho, T(1.0) / rho);
    const V3 p_w = q_i * (T_bci.q.cast<T>() * p_ci + T_bci.p.cast<T>()) + p_i;
    const V3 a = T_bcj.q.conjugate().cast<T>() * (q_j.conjugate() * (p_w - p_j) - T_bcj.p.cast<T>());
    Eigen::Matrix<T, 2, 1> r(a.x() / a.z() - T(z_j.x()), a.y() / a.z() - T(z_j.y()));
    Eigen::Map<Eigen::Matrix<T, 2, 1>> out(res);
    out = S.cast<T>() * r;
    return true;
  }
};

TEST(AnchoredReprojectionFactor, JacobiansMatchAutodiffAndCentralDifferences) {
  std::mt19937 rng(23);
  const std::vector<BlockManifold> kinds = {BlockManifold::kPose, BlockManifold::kPose, BlockManifold::kEuclidean};
  const Eigen::Matrix2d S = normalizedPlaneSqrtInfo(1.0, 458.654, 457.296);
  int tested = 0;
  for (int trial = 0; trial < 80; ++trial) {
    const Pose T_bc = randomPose(rng, 0.1, 0.3);
    const Pose T_bc2 = (trial % 2 == 0) ? T_bc : randomPose(rng, 0.1, 0.3);
    const Pose T_wi = randomPose(rng, 2.0, 3.0);
    const Pose T_wj(T_wi.q * expQuat(randVec(rng, 0.2)), T_wi.p + randVec(rng, 0.5));
    std::uniform_real_distribution<double> depth(2.0, 8.0);
    const Eigen::Vector3d p_ci(0.3 * (rng() % 100) / 100.0 - 0.15, 0.2 * (rng() % 100) / 100.0 - 0.1, 1.0);
    const double d = depth(rng);
    const Eigen::Vector3d p_cj = (T_wj * T_bc2).inverse() * (T_wi * (T_bc * (p_ci * d)));
    if (p_cj.z() < 0.5) continue;
    const Eigen::Vector2d z_j = p_cj.head<2>() / p_cj.z();
    // The landmark estimate off the truth in bearing (~2 px) and depth (5 %).
    const std::vector<std::vector<double>> x = {
        poseVec(T_wi), poseVec(T_wj), {p_ci.x() + 0.004, p_ci.y() - 0.003, 1.0 / (1.05 * d)}};
    AnchoredReprojectionFactor f(z_j, T_bc, T_bc2, S);
    Eigen::VectorXd r;
    std::vector<Eigen::MatrixXd> J;
    ASSERT_TRUE(test::analyticTangentJacobians(f, x, kinds, &r, &J));
    EXPECT_GT(r.norm(), 0.1);  // the landmark error is visible
    ceres::AutoDiffCostFunction<AnchoredTwin, 2, 7, 7, 3> ad(new AnchoredTwin{z_j, T_bc, T_bc2, S});
    EXPECT_FACTOR_JACOBIANS(f, &ad, x, kinds) << "trial " << trial;

    // With [x, y] at the anchor observation it is the thesis' inverse-depth factor (3.131).
    const Eigen::Vector2d h_i(x[2][0], x[2][1]);
    ReprojectionFactor thesis(h_i, z_j, T_bc, T_bc2, S);
    Eigen::VectorXd r_t;
    std::vector<Eigen::MatrixXd> J_t;
    ASSERT_TRUE(test::analyticTangentJacobians(thesis, {x[0], x[1], {x[2][2]}}, kinds, &r_t, &J_t));
    EXPECT_LT((r - r_t).norm(), 1e-12);
    EXPECT_LT((J[0] - J_t[0]).norm(), 1e-9 * J[0].norm());
    EXPECT_LT((J[1] - J_t[1]).norm(), 1e-9 * J[1].norm());
    EXPECT_LT((J[2].col(2) - J_t[2].col(0)).norm(), 1e-9 * J[2].norm());
    ++tested;
  }
  EXPECT_GE(tested, 50);
}

TEST(AnchorObservationFactor, ResidualAndJacobian) {
  const Eigen::Matrix2d S = normalizedPlaneSqrtInfo(1.5, 450.0, 430.0);
  const AnchorObservationFactor f(Eigen::Vector2d(0.1, -0.2), S);
  std::mt19937 rng(29);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d l = Eigen::Vector3d(0.1, -0.2, 0.3) + randVec(rng, 0.01);
    const std::vector<std::vector<double>> x = {{l.x(), l.y(), l.z()}};
    Eigen::VectorXd r;
    std::vector<Eigen::MatrixXd> J;
    ASSERT_TRUE(test::analyticTangentJacobians(f, x, {BlockManifold::kEuclidean}, &r, &J));
    EXPECT_LT((r - S * (l.head<2>() - Eigen::Vector2d(0.1, -0.2))).norm(), 1e-12);
    EXPECT_FACTOR_JACOBIANS(f, nullptr, x, {BlockManifold::kEuclidean}, {1e-6, 0.0, 0.0, 1e-7});
    EXPECT_EQ(J[0].col(2).norm(), 0.0);  // the depth is not observed by the anchor alone
  }
}

// Synchronized stereo at the anchor keyframe (5.1.1): the landmark-only factor against central
// differences, an autodiff twin, and the thesis' ReprojectionFactorSameFrame where [x, y] = h.
struct SameFrameTwin {
  Eigen::Vector2d z_2;
  Pose T_bc1, T_bc2;
  Eigen::Matrix2d S;
  template <typename T>
  bool operator()(const T* lm, T* res) const {
    using V3 = Eigen::Matrix<T, 3, 1>;
    const V3 p_c1 = V3(lm[0], lm[1], T(1.0)) / lm[2];
    const V3 p_b = T_bc1.q.cast<T>() * p_c1 + T_bc1.p.cast<T>();
    const V3 a = T_bc2.q.conjugate().cast<T>() * (p_b - T_bc2.p.cast<T>());
    Eigen::Map<Eigen::Matrix<T, 2, 1>> out(res);
    out = S.cast<T>() * Eigen::Matrix<T, 2, 1>(a.x() / a.z() - T(z_2.x()), a.y() / a.z() - T(z_2.y()));
    return true;
  }
};

TEST(AnchoredSameFrameFactor, JacobianMatchesAutodiffAndCentralDifferences) {
  std::mt19937 rng(31);
  const Eigen::Matrix2d S = normalizedPlaneSqrtInfo(1.0, 457.6, 456.1);
  for (int trial = 0; trial < 60; ++trial) {
    // A stereo pair: ~11 cm baseline, small relative rotation (as EuRoC's cam0/cam1).
    const Pose T_bc1 = randomPose(rng, 0.1, 0.1);
    const Pose T_bc2(T_bc1.q * expQuat(randVec(rng, 0.05)), T_bc1.p + T_bc1.q * Eigen::Vector3d(0.11, 0, 0));
    const Eigen::Vector3d u = randVec(rng, 1.0);
    const Eigen::Vector2d p_c1(0.3 * u.x(), 0.2 * u.y());  // normalized-plane bearing in camera 1
    const double d = 0.8 + 0.1 * trial;
    const Eigen::Vector3d p_c2 = T_bc2.inverse() * (T_bc1 * (Eigen::Vector3d(p_c1.x(), p_c1.y(), 1.0) * d));
    const Eigen::Vector2d z_2 = p_c2.head<2>() / p_c2.z();
    const AnchoredSameFrameFactor f(z_2, T_bc1, T_bc2, S);
    ceres::AutoDiffCostFunction<SameFrameTwin, 2, 3> oracle(new SameFrameTwin{z_2, T_bc1, T_bc2, S});
    // Off the true landmark: bearing and depth (10 %) errors.
    const Eigen::Vector3d l(p_c1.x() + 0.01 * std::cos(trial), p_c1.y() + 0.01 * std::sin(trial), 1.1 / d);
    const std::vector<std::vector<double>> x = {{l.x(), l.y(), l.z()}};
    EXPECT_FACTOR_JACOBIANS(f, &oracle, x, {BlockManifold::kEuclidean}, {1e-6, 1e-9, 1e-9, 1e-7});
    // The true landmark reprojects exactly; with [x, y] = h it is the thesis' same-frame factor.
    const std::vector<std::vector<double>> x_true = {{p_c1.x(), p_c1.y(), 1.0 / d}};
    Eigen::VectorXd r0, r1, r2;
    std::vector<Eigen::MatrixXd> J, J_thesis;
    ASSERT_TRUE(test::analyticTangentJacobians(f, x_true, {BlockManifold::kEuclidean}, &r0, &J));
    EXPECT_LT(r0.norm(), 1e-9);
    const ReprojectionFactorSameFrame thesis(p_c1, z_2, T_bc1, T_bc2, S);
    const std::vector<std::vector<double>> rho = {{l.z()}};
    const std::vector<std::vector<double>> x_h = {{p_c1.x(), p_c1.y(), l.z()}};
    ASSERT_TRUE(test::analyticTangentJacobians(f, x_h, {BlockManifold::kEuclidean}, &r1, &J));
    ASSERT_TRUE(test::analyticTangentJacobians(thesis, rho, {BlockManifold::kEuclidean}, &r2, &J_thesis));
    EXPECT_LT((r1 - r2).norm(), 1e-9 * (1.0 + r2.norm()));
    EXPECT_LT((J[0].col(2) - J_thesis[0].col(0)).norm(), 1e-9 * (1.0 + J_thesis[0].norm()));
  }
}

}  // namespace
}  // namespace msvio
