// UnscentedKalmanFilter (aux/ukf.h): on a linear model the unscented transform is exact, so the
// filter must equal the linear Kalman filter — mean and covariance — step for step.
#include <gtest/gtest.h>

#include <random>

#include <Eigen/LU>

#include "msvio/aux/ukf.h"

namespace msvio {
namespace {

Eigen::MatrixXd randomSpd(int n, std::mt19937& rng) {
  std::normal_distribution<double> N(0.0, 1.0);
  Eigen::MatrixXd A(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) A(i, j) = N(rng);
  return A * A.transpose() / n + 0.1 * Eigen::MatrixXd::Identity(n, n);
}

Eigen::MatrixXd randomMatrix(int r, int c, std::mt19937& rng, double scale = 1.0) {
  std::normal_distribution<double> N(0.0, scale);
  Eigen::MatrixXd A(r, c);
  for (int i = 0; i < r; ++i)
    for (int j = 0; j < c; ++j) A(i, j) = N(rng);
  return A;
}

class UkfLinear : public ::testing::TestWithParam<int> {};

TEST_P(UkfLinear, EqualsTheKalmanFilter) {
  std::mt19937 rng(100 + GetParam());
  const int n = 7, nw = 6, m = 2;
  // A model shaped like the auxiliary one: x' = F x + G w + c, z = H x + v.
  const Eigen::MatrixXd F = Eigen::MatrixXd::Identity(n, n) + randomMatrix(n, n, rng, 0.05);
  const Eigen::MatrixXd G = randomMatrix(n, nw, rng, 0.1);
  const Eigen::VectorXd c = randomMatrix(n, 1, rng, 0.1);
  const Eigen::MatrixXd H = randomMatrix(m, n, rng);
  const Eigen::MatrixXd Q = randomSpd(nw, rng);
  const Eigen::MatrixXd R = randomSpd(m, rng);
  const Eigen::MatrixXd H1 = randomMatrix(1, n, rng);
  const Eigen::MatrixXd R1 = 0.3 * Eigen::MatrixXd::Identity(1, 1);

  Eigen::VectorXd x = randomMatrix(n, 1, rng);
  Eigen::MatrixXd P = randomSpd(n, rng);
  UnscentedOptions uo;
  uo.alpha = 0.3 + 0.1 * GetParam();
  UnscentedKalmanFilter ukf(uo);
  ukf.reset(x, P);
  for (int k = 0; k < 30; ++k) {
    ASSERT_TRUE(ukf.predict([&](const Eigen::VectorXd& s, const Eigen::VectorXd& w) { return F * s + G * w + c; }, Q)
                    .ok());
    x = F * x + c;
    P = F * P * F.transpose() + G * Q * G.transpose();
    const bool two = k % 3 != 2;
    const Eigen::MatrixXd& Hk = two ? H : H1;
    const Eigen::MatrixXd& Rk = two ? R : R1;
    const Eigen::VectorXd z = randomMatrix(static_cast<int>(Hk.rows()), 1, rng);
    double d2 = 0.0;
    ASSERT_TRUE(ukf.update([&](const Eigen::VectorXd& s) { return Eigen::VectorXd(Hk * s); }, z, Rk, 0.0, &d2));
    const Eigen::MatrixXd S = Hk * P * Hk.transpose() + Rk;
    const Eigen::MatrixXd K = P * Hk.transpose() * S.inverse();
    const Eigen::VectorXd r = z - Hk * x;
    EXPECT_NEAR(d2, r.dot(S.inverse() * r), 1e-9 * (1.0 + d2));
    x = x + K * r;
    P = (Eigen::MatrixXd::Identity(n, n) - K * Hk) * P;
    P = 0.5 * (P + P.transpose());
    ASSERT_LT((ukf.mean() - x).norm(), 1e-9 * (1.0 + x.norm())) << "step " << k;
    ASSERT_LT((ukf.covariance() - P).norm(), 1e-9 * (1.0 + P.norm())) << "step " << k;
  }
}

INSTANTIATE_TEST_SUITE_P(Alphas, UkfLinear, ::testing::Range(0, 6));

TEST(Ukf, GateSkipsAnOutlier) {
  UnscentedKalmanFilter ukf;
  ukf.reset(Eigen::VectorXd::Zero(1), Eigen::MatrixXd::Identity(1, 1));
  double d2 = 0.0;
  const auto h = [](const Eigen::VectorXd& s) { return s; };
  EXPECT_FALSE(ukf.update(h, Eigen::VectorXd::Constant(1, 10.0), Eigen::MatrixXd::Identity(1, 1), 9.0, &d2));
  EXPECT_NEAR(d2, 50.0, 1e-9);  // 10² / (1 + 1)
  EXPECT_EQ(ukf.mean()(0), 0.0);
  EXPECT_TRUE(ukf.update(h, Eigen::VectorXd::Constant(1, 1.0), Eigen::MatrixXd::Identity(1, 1), 9.0));
  EXPECT_NEAR(ukf.mean()(0), 0.5, 1e-12);
}

TEST(Ukf, RefusesANonPositiveCovariance) {
  UnscentedKalmanFilter ukf;
  ukf.reset(Eigen::VectorXd::Zero(2), Eigen::MatrixXd::Zero(2, 2));
  EXPECT_FALSE(ukf.predict([](const Eigen::VectorXd& s, const Eigen::VectorXd&) { return s; },
                           Eigen::MatrixXd::Identity(1, 1))
                   .ok());
}

}  // namespace
}  // namespace msvio
