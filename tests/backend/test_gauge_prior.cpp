// GaugePriorFactor (4.2.3).
#include <random>

#include <ceres/autodiff_cost_function.h>
#include <gtest/gtest.h>

#include "backend/jacobian_check.h"
#include "msvio/backend/factors/gauge_prior.h"
#include "msvio/core/so3.h"

namespace msvio {
namespace {

using test::poseVec;
using test::randomPose;
using test::randVec;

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
  opt.yaw = GaugeYaw::kZyx;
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
    // Residual tolerance relative to |r| (up to ~1e4 · π here): the twin's atan2 wrap.
    EXPECT_FACTOR_JACOBIANS(f, &ad, x, kinds, {1e-6, 1e-10, 1e-8, 1e-7}) << "trial " << trial;
    // Roll and pitch about the body axes change yaw only through the attitude: position columns
    // of the yaw row are zero (4.12) and the position block is identity/σ (4.10).
    EXPECT_EQ((J[0].block<1, 3>(3, 0).norm()), 0.0);
  }
}

struct HeadingGaugeTwin {
  Eigen::Vector3d p0;
  Eigen::Matrix3d R0;
  double wp, wy;
  template <typename T>
  bool operator()(const T* pose, T* res) const {
    const Eigen::Quaternion<T> q = Eigen::Map<const Eigen::Quaternion<T>>(pose + 3).normalized();
    const Eigen::Matrix<T, 3, 3> N = q.toRotationMatrix() * R0.transpose().cast<T>();
    for (int i = 0; i < 3; ++i) res[i] = T(wp) * (pose[i] - T(p0[i]));
    res[3] = T(wy) * atan2(N(1, 0) - N(0, 1), N(0, 0) + N(1, 1));
    return true;
  }
};

TEST(GaugePriorFactor, HeadingAboutTheVerticalForAnyMounting) {
  std::mt19937 rng(29);
  GaugePriorOptions opt;
  opt.yaw = GaugeYaw::kHeading;
  const std::vector<BlockManifold> kinds = {BlockManifold::kPose};
  for (int trial = 0; trial < 60; ++trial) {
    // Any attitude (an x-up IMU included), a heading change up to ±0.9 π and a tilt change.
    const Pose T0 = Pose(Eigen::Quaterniond(expSO3(randVec(rng, 3.0))), randVec(rng, 3.0));
    const double dpsi = 0.9 * M_PI * (2.0 * trial / 59.0 - 1.0);
    const Eigen::Matrix3d R = rotZ(dpsi) * T0.R();
    const Pose T(Eigen::Quaterniond(R), T0.p + randVec(rng, 0.05));
    GaugePriorFactor f(T0, opt);
    const std::vector<std::vector<double>> x = {poseVec(T)};
    Eigen::VectorXd r;
    std::vector<Eigen::MatrixXd> J;
    ASSERT_TRUE(test::analyticTangentJacobians(f, x, kinds, &r, &J));
    EXPECT_NEAR(r[3], 1e4 * dpsi, 1e-6) << "trial " << trial;  // a pure turn about e_z is its heading
    // A tilt of the body about a horizontal world axis leaves the heading alone.
    const Eigen::Matrix3d R_tilt = Eigen::AngleAxisd(0.01, Eigen::Vector3d(0.6, 0.8, 0.0)).toRotationMatrix() * R;
    const std::vector<std::vector<double>> xt = {poseVec(Pose(Eigen::Quaterniond(R_tilt), T.p))};
    Eigen::VectorXd rt;
    std::vector<Eigen::MatrixXd> Jt;
    ASSERT_TRUE(test::analyticTangentJacobians(f, xt, kinds, &rt, &Jt));
    EXPECT_NEAR(rt[3], r[3], 1e4 * 1e-4) << "trial " << trial;  // second order in the 0.01 rad tilt
    ceres::AutoDiffCostFunction<HeadingGaugeTwin, 4, 7> ad(new HeadingGaugeTwin{T0.p, T0.R(), 100.0, 1e4});
    EXPECT_FACTOR_JACOBIANS(f, &ad, x, kinds, {1e-6, 1e-10, 1e-8, 1e-7}) << "trial " << trial;
    // Near q_0 the heading row is the world-z part of the turn: ∂ψ/∂δθ = e_zᵀ R (see the header).
    if (std::fabs(dpsi) < 0.05) {
      const Eigen::RowVector3d expect = 1e4 * Eigen::RowVector3d(R.row(2));
      EXPECT_LT((J[0].block<1, 3>(3, 3) - expect).norm(), 1e4 * 0.06) << "trial " << trial;
    }
  }
  // The ZYX yaw of an x-up body (pitch 67°) changes under a pure tilt, the heading does not.
  const Eigen::Matrix3d R_xup = Eigen::AngleAxisd(-0.5 * M_PI + 0.4, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d R_tilted = Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitX()).toRotationMatrix() * R_xup;
  EXPECT_GT(std::fabs(wrapAngle(yawOf(R_tilted) - yawOf(R_xup))), 0.015);  // ≈ 0.01 / cos 67°
  GaugePriorFactor heading(Pose(Eigen::Quaterniond(R_xup), Eigen::Vector3d::Zero()), opt);
  const std::vector<std::vector<double>> xt = {poseVec(Pose(Eigen::Quaterniond(R_tilted), Eigen::Vector3d::Zero()))};
  Eigen::VectorXd rt;
  std::vector<Eigen::MatrixXd> Jt;
  ASSERT_TRUE(test::analyticTangentJacobians(heading, xt, kinds, &rt, &Jt));
  EXPECT_LT(std::fabs(rt[3]), 1e4 * 1e-4);
  // auto (the default): the thesis' ZYX yaw for a level-mounted body, the heading for the x-up one.
  const GaugePriorOptions defaults;
  EXPECT_EQ(defaults.yaw, GaugeYaw::kAuto);
  EXPECT_EQ(GaugePriorFactor(Pose(Eigen::Quaterniond(rotZ(2.0) * expSO3(Eigen::Vector3d(0.3, -0.4, 0.0))),
                                  Eigen::Vector3d::Zero()),
                             defaults)
                .yawKind(),
            GaugeYaw::kZyx);
  EXPECT_EQ(GaugePriorFactor(Pose(Eigen::Quaterniond(R_xup), Eigen::Vector3d::Zero()), defaults).yawKind(),
            GaugeYaw::kHeading);
}

}  // namespace
}  // namespace msvio
