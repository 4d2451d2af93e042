// BiasPriorFactor (the first-window bias prior).
#include <random>

#include <gtest/gtest.h>

#include "backend/jacobian_check.h"
#include "msvio/backend/factors/bias_prior.h"

namespace msvio {
namespace {

using test::randVec;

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
    EXPECT_FACTOR_JACOBIANS(f, nullptr, {sb}, kinds, {1e-8, 0.0, 0.0, 1e-6}) << "trial " << trial;
    EXPECT_EQ(J[0].leftCols<3>().norm(), 0.0);
  }
}

}  // namespace
}  // namespace msvio
