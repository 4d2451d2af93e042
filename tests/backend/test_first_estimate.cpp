// FirstEstimateCostFunction (first-estimate Jacobians).
#include <random>

#include <gtest/gtest.h>

#include "backend/jacobian_check.h"
#include "msvio/backend/factors/first_estimate.h"
#include "msvio/backend/factors/reprojection_factor.h"

namespace msvio {
namespace {

using test::poseVec;
using test::randomPose;
using test::randVec;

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
