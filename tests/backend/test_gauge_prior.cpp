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

}  // namespace
}  // namespace msvio
