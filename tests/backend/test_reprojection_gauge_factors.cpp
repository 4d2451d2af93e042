#include <random>

#include <ceres/autodiff_cost_function.h>
#include <gtest/gtest.h>

#include "backend/jacobian_check.h"
#include "msvio/backend/factors/anchored_reprojection_factor.h"
#include "msvio/backend/factors/bias_prior.h"
#include "msvio/backend/factors/first_estimate.h"
#include "msvio/backend/factors/gauge_prior.h"
#include "msvio/backend/factors/reprojection_factor.h"
#include "msvio/core/so3.h"

namespace msvio {
namespace {

Eigen::Vector3d randVec(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  return scale * Eigen::Vector3d(u(rng), u(rng), u(rng));
}

Pose randomPose(std::mt19937& rng, double pscale, double rscale) {
  return Pose(expQuat(randVec(rng, rscale)), randVec(rng, pscale));
}

std::vector<double> poseVec(const Pose& T) {
  return {T.p.x(), T.p.y(), T.p.z(), T.q.x(), T.q.y(), T.q.z(), T.q.w()};
}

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
    Eigen::VectorXd r_ad;
    std::vector<Eigen::MatrixXd> J_ad;
    ASSERT_TRUE(test::analyticTangentJacobians(ad, x, kinds, &r_ad, &J_ad));
    EXPECT_LT((r - r_ad).norm(), 1e-9);
    EXPECT_LT(test::maxRelativeDifference(J_ad, J), 1e-10) << "trial " << trial;
    const auto J_nd = test::numericTangentJacobians(f, x, kinds, 1e-6);
    EXPECT_LT(test::maxRelativeDifference(J_nd, J), 1e-6) << "trial " << trial;
    ++tested;
  }
  EXPECT_GE(tested, 50);
}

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
    Eigen::VectorXd r_ad;
    std::vector<Eigen::MatrixXd> J_ad;
    ASSERT_TRUE(test::analyticTangentJacobians(ad, x, kinds, &r_ad, &J_ad));
    EXPECT_LT((r - r_ad).norm(), 1e-9);
    EXPECT_LT(test::maxRelativeDifference(J_ad, J), 1e-10) << "trial " << trial;
    const auto J_nd = test::numericTangentJacobians(f, x, kinds, 1e-6);
    EXPECT_LT(test::maxRelativeDifference(J_nd, J), 1e-6) << "trial " << trial;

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
    const auto J_nd = test::numericTangentJacobians(f, x, {BlockManifold::kEuclidean}, 1e-7);
    EXPECT_LT(test::maxRelativeDifference(J_nd, J), 1e-6);
    EXPECT_EQ(J[0].col(2).norm(), 0.0);  // the depth is not observed by the anchor alone
  }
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
    const auto J_nd = test::numericTangentJacobians(f, x, {BlockManifold::kEuclidean}, 1e-7);
    EXPECT_LT(test::maxRelativeDifference(J_nd, J), 1e-6);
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

struct GaugeTwin {
  Eigen::Vector3d p0;
  double yaw0, wp, wy;
  template <typename T>
  bool operator()(const T* pose, T* res) const {
    const Eigen::Quaternion<T> q = Eigen::Map<const Eigen::Quaternion<T>>(pose + 3).normalized();
    const Eigen::Matrix<T, 3, 3> R = q.toRotationMatrix();
    for (int i = 0; i < 3; ++i) res[i] = T(wp) * (pose[i] - T(p0[i]));
    T dyaw = atan2(R(1, 0), R(0, 0)) - T(yaw0);
    // wrap to (−π, π] (the offset does not change the derivative)
    while (dyaw > T(M_PI)) dyaw -= T(2 * M_PI);
    while (dyaw <= T(-M_PI)) dyaw += T(2 * M_PI);
    res[3] = T(wy) * dyaw;
    return true;
  }
};

TEST(GaugePriorFactor, ResidualAndJacobianMatchAutodiffAndCentralDifferences) {
  std::mt19937 rng(23);
  GaugePriorOptions opt;
  EXPECT_DOUBLE_EQ(opt.sigma_position, 0.01);
  EXPECT_DOUBLE_EQ(opt.sigma_yaw, 1e-4);
  const std::vector<BlockManifold> kinds = {BlockManifold::kPose};
  for (int trial = 0; trial < 60; ++trial) {
    const Pose T0 = randomPose(rng, 3.0, 3.0);
    // Bounded roll/pitch (yaw undefined at ±90° pitch) and a yaw change that may cross ±π.
    const Eigen::Quaterniond q =
        Eigen::Quaterniond(rotZ(yawOf(T0.R()) + 0.5 * trial / 60.0 * M_PI)) * expQuat(Eigen::Vector3d(randVec(rng, 0.6)));
    const Pose T(q, T0.p + randVec(rng, 0.05));
    GaugePriorFactor f(T0, opt);
    const std::vector<std::vector<double>> x = {poseVec(T)};
    Eigen::VectorXd r;
    std::vector<Eigen::MatrixXd> J;
    ASSERT_TRUE(test::analyticTangentJacobians(f, x, kinds, &r, &J));
    EXPECT_LT((r.head<3>() - (T.p - T0.p) / 0.01).norm(), 1e-9);
    EXPECT_NEAR(r[3], 1e4 * wrapAngle(yawOf(T.R()) - yawOf(T0.R())), 1e-6);
    ceres::AutoDiffCostFunction<GaugeTwin, 4, 7> ad(new GaugeTwin{T0.p, yawOf(T0.R()), 100.0, 1e4});
    Eigen::VectorXd r_ad;
    std::vector<Eigen::MatrixXd> J_ad;
    ASSERT_TRUE(test::analyticTangentJacobians(ad, x, kinds, &r_ad, &J_ad));
    EXPECT_LT((r - r_ad).norm(), 1e-8);
    EXPECT_LT(test::maxRelativeDifference(J_ad, J), 1e-10) << "trial " << trial;
    const auto J_nd = test::numericTangentJacobians(f, x, kinds, 1e-7);
    EXPECT_LT(test::maxRelativeDifference(J_nd, J), 1e-6) << "trial " << trial;
    // Roll and pitch about the body axes change yaw only through the attitude: position columns
    // of the yaw row are zero (4.12) and the position block is identity/σ (4.10).
    EXPECT_EQ((J[0].block<1, 3>(3, 0).norm()), 0.0);
  }
}

// The first-window bias prior: residual and Jacobian against central differences (velocity
// columns must be exactly zero).
TEST(BiasPriorFactor, ResidualAndJacobianMatchCentralDifferences) {
  std::mt19937 rng(29);
  BiasPriorOptions opt;
  opt.sigma_acc_bias = 0.2;
  opt.sigma_gyro_bias = 0.05;
  const std::vector<BlockManifold> kinds = {BlockManifold::kEuclidean};
  for (int trial = 0; trial < 60; ++trial) {
    const Eigen::Vector3d b_a0 = randVec(rng, 0.3), b_w0 = randVec(rng, 0.05);
    BiasPriorFactor f(b_a0, b_w0, opt);
    std::vector<double> sb(9);
    for (double& v : sb) v = std::normal_distribution<double>(0.0, 0.5)(rng);
    Eigen::VectorXd r;
    std::vector<Eigen::MatrixXd> J;
    ASSERT_TRUE(test::analyticTangentJacobians(f, {sb}, kinds, &r, &J));
    const Eigen::Map<const Eigen::Matrix<double, 9, 1>> x(sb.data());
    EXPECT_LT((r.head<3>() - (x.segment<3>(3) - b_a0) / 0.2).norm(), 1e-12);
    EXPECT_LT((r.tail<3>() - (x.segment<3>(6) - b_w0) / 0.05).norm(), 1e-12);
    const auto J_nd = test::numericTangentJacobians(f, {sb}, kinds, 1e-6);
    EXPECT_LT(test::maxRelativeDifference(J_nd, J), 1e-8) << "trial " << trial;
    EXPECT_EQ(J[0].leftCols<3>().norm(), 0.0);
  }
}

// First-estimate wrapper: the residual is the wrapped factor's at the current values, the
// Jacobians are the wrapped factor's at the first estimates (blocks without one: current values).
TEST(FirstEstimateCostFunction, ResidualAtCurrentJacobiansAtFirstEstimate) {
  std::mt19937 rng(31);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector2d h_i(0.1 * randVec(rng, 1.0).x(), 0.1 * randVec(rng, 1.0).y());
    const Eigen::Vector2d h_j = h_i + 0.01 * randVec(rng, 1.0).head<2>();
    const Pose T_bc(expQuat(randVec(rng, 0.1)), randVec(rng, 0.05));
    const ReprojectionFactor inner(h_i, h_j, T_bc, T_bc, Eigen::Matrix2d::Identity() * 400.0);
    const Pose T_i = randomPose(rng, 0.3, 1.0);
    const Pose T_j(T_i.q * expQuat(randVec(rng, 0.05)), T_i.p + randVec(rng, 0.3));
    const Pose T_i_hat(T_i.q * expQuat(randVec(rng, 0.02)), T_i.p + randVec(rng, 0.05));
    std::vector<double> x_i = poseVec(T_i), x_j = poseVec(T_j), x_i_hat = poseVec(T_i_hat);
    double rho = 0.4;
    FirstEstimateCostFunction wrapped(
        std::make_unique<ReprojectionFactor>(h_i, h_j, T_bc, T_bc, Eigen::Matrix2d::Identity() * 400.0),
        {x_i_hat.data(), nullptr, nullptr});
    const double* cur[3] = {x_i.data(), x_j.data(), &rho};
    const double* fej[3] = {x_i_hat.data(), x_j.data(), &rho};
    Eigen::Vector2d r_w, r_cur, r_fej;
    Eigen::Matrix<double, 2, 7, Eigen::RowMajor> Ji_w, Jj_w, Ji_f, Jj_f;
    Eigen::Vector2d Jd_w, Jd_f;
    double* jac_w[3] = {Ji_w.data(), Jj_w.data(), Jd_w.data()};
    double* jac_f[3] = {Ji_f.data(), Jj_f.data(), Jd_f.data()};
    ASSERT_TRUE(wrapped.Evaluate(cur, r_w.data(), jac_w));
    ASSERT_TRUE(inner.Evaluate(cur, r_cur.data(), nullptr));
    ASSERT_TRUE(inner.Evaluate(fej, r_fej.data(), jac_f));
    EXPECT_EQ((r_w - r_cur).norm(), 0.0);
    EXPECT_EQ((Ji_w - Ji_f).norm(), 0.0);
    EXPECT_EQ((Jj_w - Jj_f).norm(), 0.0);
    EXPECT_EQ((Jd_w - Jd_f).norm(), 0.0);
    EXPECT_GT((r_fej - r_cur).norm(), 0.0);  // the two points really differ
  }
}

}  // namespace
}  // namespace msvio
