#include <random>

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <gtest/gtest.h>

#include "backend/jacobian_check.h"
#include "msvio/backend/covariance.h"
#include "msvio/backend/marginalization.h"
#include "msvio/core/so3.h"

namespace msvio {
namespace {

Eigen::MatrixXd randn(std::mt19937& rng, int r, int c) {
  std::normal_distribution<double> n01(0.0, 1.0);
  Eigen::MatrixXd M(r, c);
  for (int i = 0; i < r; ++i) {
    for (int j = 0; j < c; ++j) M(i, j) = n01(rng);
  }
  return M;
}

// A linear residual r(x) = A x + c over Euclidean blocks (a "factor" for the builder).
class LinearCost : public ceres::CostFunction {
 public:
  LinearCost(std::vector<Eigen::MatrixXd> A, Eigen::VectorXd c) : A_(std::move(A)), c_(std::move(c)) {
    set_num_residuals(static_cast<int>(c_.size()));
    for (const auto& a : A_) mutable_parameter_block_sizes()->push_back(static_cast<int>(a.cols()));
  }
  bool Evaluate(double const* const* x, double* residuals, double** jacobians) const override {
    Eigen::Map<Eigen::VectorXd> r(residuals, c_.size());
    r = c_;
    for (size_t k = 0; k < A_.size(); ++k) {
      r += A_[k] * Eigen::Map<const Eigen::VectorXd>(x[k], A_[k].cols());
      if (jacobians && jacobians[k]) {
        Eigen::Map<test::RowMatrix>(jacobians[k], A_[k].rows(), A_[k].cols()) = A_[k];
      }
    }
    return true;
  }

 private:
  std::vector<Eigen::MatrixXd> A_;
  Eigen::VectorXd c_;
};

// (a) For a linear Gaussian problem, the prior equals the exact marginal: its information is the
// inverse of the marginal covariance block (H^-1)_rr, and its minimizer is the full solution's r-part.
TEST(Marginalization, LinearGaussianPriorEqualsExactMarginal) {
  std::mt19937 rng(31);
  for (int trial = 0; trial < 50; ++trial) {
    const int m = 3 + trial % 5, k = 4 + trial % 7, rows = 3 * (m + k);
    const Eigen::MatrixXd J = randn(rng, rows, m + k);
    const Eigen::VectorXd r = randn(rng, rows, 1);
    const LinearSystem sys = linearSystemFromJacobian(J, r);
    const LinearPrior prior = priorFromLinearSystem(schurComplement(sys, m, 1e-10), 1e-10);
    ASSERT_EQ(prior.rank, k);
    const Eigen::MatrixXd Hinv = sys.H.inverse();
    const Eigen::MatrixXd info_exact = Hinv.bottomRightCorner(k, k).inverse();
    const Eigen::MatrixXd info_prior = prior.J.transpose() * prior.J;
    EXPECT_LT((info_prior - info_exact).norm(), 1e-9 * info_exact.norm());
    // Minimizer: full solution δ* = −H^-1 b; the prior's minimizer solves J δ = −r0.
    const Eigen::VectorXd full = -Hinv * sys.b;
    const Eigen::VectorXd mine = prior.J.colPivHouseholderQr().solve(-prior.r0);
    EXPECT_LT((mine - full.tail(k)).norm(), 1e-9 * (1.0 + full.norm()));
    // Gradient at δ = 0 is b̃ = J^T r0.
    const LinearSystem red = schurComplement(sys, m, 1e-10);
    EXPECT_LT((prior.J.transpose() * prior.r0 - red.b).norm(), 1e-9 * (1.0 + red.b.norm()));
  }
}

// The same through the builder (block bookkeeping, ordering) and the MarginalizationFactor.
TEST(Marginalization, BuilderAndFactorReproduceExactMarginal) {
  std::mt19937 rng(37);
  // Blocks: a (3, marginalized), b (2), c (4, marginalized), d (3). Factors: (a,b), (a,c,d), (c).
  std::vector<double> a(3, 0.1), b(2, -0.2), c(4, 0.3), d(3, 0.05);
  std::vector<std::pair<std::vector<Eigen::MatrixXd>, Eigen::VectorXd>> costs = {
      {{randn(rng, 5, 3), randn(rng, 5, 2)}, randn(rng, 5, 1)},
      {{randn(rng, 8, 3), randn(rng, 8, 4), randn(rng, 8, 3)}, randn(rng, 8, 1)},
      {{randn(rng, 6, 4)}, randn(rng, 6, 1)}};
  std::vector<std::vector<const double*>> blocks = {{a.data(), b.data()}, {a.data(), c.data(), d.data()}, {c.data()}};
  MarginalizationBuilder builder;
  builder.addParameterBlock(makeBlockInfo(a.data(), BlockManifold::kEuclidean, 3));
  builder.addParameterBlock(makeBlockInfo(b.data(), BlockManifold::kEuclidean, 2));
  builder.addParameterBlock(makeBlockInfo(c.data(), BlockManifold::kEuclidean, 4));
  builder.addParameterBlock(makeBlockInfo(d.data(), BlockManifold::kEuclidean, 3));
  // Dense reference: columns [a c | b d], rows stacked.
  Eigen::MatrixXd Jfull = Eigen::MatrixXd::Zero(19, 12);
  Eigen::VectorXd rfull(19);
  const std::vector<std::vector<int>> col_of = {{0, 7}, {0, 3, 9}, {3}};
  int row = 0;
  for (size_t f = 0; f < costs.size(); ++f) {
    LinearCost cost(costs[f].first, costs[f].second);
    ASSERT_TRUE(builder.addResidualBlock(&cost, nullptr, blocks[f]).ok());
    Eigen::VectorXd rr(cost.num_residuals());
    std::vector<double*> none(blocks[f].size(), nullptr);
    cost.Evaluate(blocks[f].data(), rr.data(), nullptr);
    rfull.segment(row, rr.size()) = rr;
    for (size_t k = 0; k < blocks[f].size(); ++k) {
      Jfull.block(row, col_of[f][k], rr.size(), costs[f].first[k].cols()) = costs[f].first[k];
    }
    row += static_cast<int>(rr.size());
  }
  MarginalizationOptions opt;
  auto prior = builder.marginalize({a.data(), c.data()}, opt);
  ASSERT_TRUE(prior.ok()) << prior.status().message();
  ASSERT_EQ(prior->blocks.size(), 2u);
  EXPECT_EQ(prior->blocks[0].address, b.data());
  EXPECT_EQ(prior->blocks[1].address, d.data());
  const LinearSystem sys = linearSystemFromJacobian(Jfull, rfull);
  const Eigen::MatrixXd info_exact = sys.H.inverse().bottomRightCorner(5, 5).inverse();
  EXPECT_LT((prior->J.transpose() * prior->J - info_exact).norm(), 1e-9 * info_exact.norm());

  // The factor: r(x) = r0 + J (x − x0), so the cost of moving b, d is the exact marginal's.
  MarginalizationFactor factor(std::make_shared<MarginalizationPrior>(*prior));
  std::vector<double> b2 = {0.3, 0.1}, d2 = {-0.1, 0.2, 0.4};
  const double* params[2] = {b2.data(), d2.data()};
  Eigen::VectorXd res(factor.num_residuals());
  ASSERT_TRUE(factor.Evaluate(params, res.data(), nullptr));
  Eigen::VectorXd dx(5);
  dx << b2[0] - b[0], b2[1] - b[1], d2[0] - d[0], d2[1] - d[1], d2[2] - d[2];
  const LinearSystem red = schurComplement(sys, 7, 1e-10);
  const double cost_factor = 0.5 * res.squaredNorm() - 0.5 * prior->r0.squaredNorm();
  const double cost_exact = 0.5 * dx.dot(red.H * dx) + red.b.dot(dx);
  EXPECT_NEAR(cost_factor, cost_exact, 1e-9 * (1.0 + std::abs(cost_exact)));
  // A residual that touches no marginalized block is refused (it would be counted twice).
  LinearCost lone({randn(rng, 2, 2)}, randn(rng, 2, 1));
  ASSERT_TRUE(builder.addResidualBlock(&lone, nullptr, {b.data()}).ok());
  EXPECT_FALSE(builder.marginalize({a.data(), c.data()}, opt).ok());
}

// (b) The factor's Jacobian over pose, quaternion and Euclidean blocks, away from x0.
TEST(MarginalizationFactor, JacobianMatchesCentralDifferences) {
  std::mt19937 rng(41);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto rv = [&](double s) { return Eigen::Vector3d(s * u(rng), s * u(rng), s * u(rng)); };
  for (int trial = 0; trial < 50; ++trial) {
    auto prior = std::make_shared<MarginalizationPrior>();
    std::vector<std::vector<double>> x0(3), x(3);
    const Eigen::Quaterniond q0 = expQuat(rv(3.0)), q0b = expQuat(rv(3.0));
    const Eigen::Vector3d p0 = rv(2.0);
    x0[0] = {p0.x(), p0.y(), p0.z(), q0.x(), q0.y(), q0.z(), q0.w()};
    x0[1] = {q0b.x(), q0b.y(), q0b.z(), q0b.w()};
    x0[2] = {u(rng), u(rng), u(rng), u(rng), u(rng)};
    const Eigen::Quaterniond q = q0 * expQuat(rv(0.5)), qb = q0b * expQuat(rv(0.5));
    const Eigen::Vector3d p = p0 + rv(0.3);
    x[0] = {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()};
    x[1] = {qb.x(), qb.y(), qb.z(), qb.w()};
    x[2] = x0[2];
    for (double& v : x[2]) v += 0.2 * u(rng);
    prior->blocks = {makeBlockInfo(nullptr, BlockManifold::kPose), makeBlockInfo(nullptr, BlockManifold::kQuaternion),
                     makeBlockInfo(nullptr, BlockManifold::kEuclidean, 5)};
    for (int k = 0; k < 3; ++k) prior->x0.push_back(Eigen::Map<Eigen::VectorXd>(x0[k].data(), x0[k].size()));
    prior->J = randn(rng, 14, 14);
    prior->r0 = randn(rng, 14, 1);
    MarginalizationFactor f(prior);
    const std::vector<BlockManifold> kinds = {BlockManifold::kPose, BlockManifold::kQuaternion,
                                              BlockManifold::kEuclidean};
    EXPECT_FACTOR_JACOBIANS(f, nullptr, x, kinds, {1e-7, 0.0, 0.0, 1e-6}) << "trial " << trial;
    // At x0 the residual is r0 and the Jacobian is J itself (D = I).
    Eigen::VectorXd r_at0;
    std::vector<Eigen::MatrixXd> J0;
    ASSERT_TRUE(test::analyticTangentJacobians(f, x0, kinds, &r_at0, &J0));
    EXPECT_LT((r_at0 - prior->r0).norm(), 1e-12);
    EXPECT_LT((J0[0] - prior->J.leftCols(6)).norm(), 1e-12);
  }
}

// (c) Thresholding removes null-space directions: a system that only sees differences of its
// blocks (a gauge freedom) yields a prior of reduced rank whose J annihilates the null space.
TEST(Marginalization, EigenvalueThresholdRemovesNullSpace) {
  std::mt19937 rng(43);
  for (int trial = 0; trial < 50; ++trial) {
    // x = [x_m (3), x_1 (3), x_2 (3)]; residuals depend on x_1 − x_m and x_2 − x_1 only.
    const Eigen::MatrixXd A1 = randn(rng, 6, 3), A2 = randn(rng, 6, 3);
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(12, 9);
    J.block(0, 0, 6, 3) = -A1;
    J.block(0, 3, 6, 3) = A1;
    J.block(6, 3, 6, 3) = -A2;
    J.block(6, 6, 6, 3) = A2;
    const Eigen::VectorXd r = randn(rng, 12, 1);
    const LinearSystem sys = linearSystemFromJacobian(J, r);
    const LinearSystem red = schurComplement(sys, 3, 1e-8);
    const LinearPrior p = priorFromLinearSystem(red, 1e-8);
    EXPECT_EQ(p.rank, 3);  // 6 kept dimensions minus the 3-D common translation
    Eigen::MatrixXd N(6, 3);
    N << Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Identity();
    EXPECT_LT((p.J * N).norm(), 1e-9 * p.J.norm());
    EXPECT_TRUE(p.r0.allFinite());
    EXPECT_LT(p.r0.norm(), 1e6);
    EXPECT_GT(p.min_kept_eigenvalue, 1e-3);
    // Without the threshold the numerically-zero eigenvalues survive and blow up r0 = D^-½ V^T b.
    const LinearPrior loose = priorFromLinearSystem(red, -1.0);
    EXPECT_EQ(loose.rank, 6);
  }
}

// The full-rank (Cholesky) and rank-deficient (eigendecomposition) paths of the prior agree with
// the thresholding of (3.207): an eigenvalue just under ε is dropped, one just over it is kept,
// and the kept part reproduces H and b exactly on the kept subspace.
TEST(Marginalization, PriorKeepsExactlyTheEigenvaluesAboveThreshold) {
  std::mt19937 rng(53);
  const double eps = 1e-6;
  for (int trial = 0; trial < 50; ++trial) {
    const int n = 6 + trial % 10;
    const Eigen::MatrixXd Q = randn(rng, n, n).householderQr().householderQ();
    Eigen::VectorXd lam = (randn(rng, n, 1).array().abs() + 0.1).matrix();
    const bool deficient = trial % 2 == 1;
    lam[0] = deficient ? 0.5 * eps : 2.0 * eps;
    LinearSystem sys;
    sys.H = Q * lam.asDiagonal() * Q.transpose();
    sys.b = sys.H * randn(rng, n, 1);  // b in the range of H
    const LinearPrior p = priorFromLinearSystem(sys, eps);
    ASSERT_EQ(p.rank, deficient ? n - 1 : n) << "trial " << trial;
    // Information and gradient of the prior = H and b restricted to the kept eigenvectors.
    const Eigen::MatrixXd Pk = Q.rightCols(p.rank) * Q.rightCols(p.rank).transpose();
    EXPECT_LT((p.J.transpose() * p.J - Pk * sys.H * Pk).norm(), 1e-9 * sys.H.norm());
    EXPECT_LT((p.J.transpose() * p.r0 - Pk * sys.b).norm(), 1e-7 * (1.0 + sys.b.norm()));
  }
}

// Latest-state covariance (4.1) against full inversion.
TEST(Covariance, BottomRightBlockMatchesFullInverse) {
  std::mt19937 rng(47);
  for (int trial = 0; trial < 50; ++trial) {
    const int n = 30 + trial;
    const Eigen::MatrixXd A = randn(rng, n + 10, n);
    const Eigen::MatrixXd H = A.transpose() * A + 1e-3 * Eigen::MatrixXd::Identity(n, n);
    const Eigen::MatrixXd Hinv = H.inverse();
    const int start = trial % (n - 15);
    auto cov = blockCovariance(H, start, 15);
    ASSERT_TRUE(cov.ok()) << cov.status().message();
    EXPECT_LT((*cov - Hinv.block(start, start, 15, 15)).norm(), 1e-8 * Hinv.block(start, start, 15, 15).norm());
    // Scattered indices, in a chosen order.
    std::vector<int> idx = {n - 1, 2, n / 2};
    auto cs = marginalCovariance(H, idx);
    ASSERT_TRUE(cs.ok());
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) EXPECT_NEAR((*cs)(a, b), Hinv(idx[a], idx[b]), 1e-8 * Hinv.norm());
    }
  }
  // Not positive definite: refused.
  Eigen::MatrixXd S = Eigen::MatrixXd::Identity(20, 20);
  S(3, 3) = 0.0;
  EXPECT_FALSE(blockCovariance(S, 15, 5).ok());
}

// The same with a window-like structure: leading inverse depths mutually uncoupled.
TEST(Covariance, DiagonalLeadingBlockFastPathMatchesFullInverse) {
  std::mt19937 rng(53);
  std::uniform_int_distribution<int> pick(0, 9);
  for (int trial = 0; trial < 10; ++trial) {
    const int nd = 60, nm = 10 * 15;  // 60 inverse depths, 10 keyframes × 15
    const int n = nd + nm;
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
    // Motion block: chain of random SPD couplings between consecutive keyframes.
    for (int kf = 0; kf + 1 < 10; ++kf) {
      const Eigen::MatrixXd Jk = randn(rng, 15, 30);
      H.block(nd + 15 * kf, nd + 15 * kf, 30, 30) += Jk.transpose() * Jk;
    }
    // Each depth observed from three keyframes: a 2×(1 + 6) Jacobian per observation.
    for (int l = 0; l < nd; ++l) {
      for (int o = 0; o < 3; ++o) {
        const int kf = pick(rng);
        Eigen::MatrixXd Jo = randn(rng, 2, 7);
        std::vector<int> cols = {l};
        for (int c = 0; c < 6; ++c) cols.push_back(nd + 15 * kf + c);
        for (int a = 0; a < 7; ++a) {
          for (int b = 0; b < 7; ++b) H(cols[a], cols[b]) += Jo.col(a).dot(Jo.col(b));
        }
      }
    }
    H += 1e-6 * Eigen::MatrixXd::Identity(n, n);
    const Eigen::MatrixXd Hinv = H.inverse();
    auto fast = blockCovariance(H, n - 15, 15, nd);
    auto dense = blockCovariance(H, n - 15, 15, 0);
    ASSERT_TRUE(fast.ok()) << fast.status().message();
    ASSERT_TRUE(dense.ok());
    const Eigen::MatrixXd ref = Hinv.bottomRightCorner(15, 15);
    EXPECT_LT((*fast - ref).norm(), 1e-7 * ref.norm());
    EXPECT_LT((*dense - ref).norm(), 1e-7 * ref.norm());
  }
  // A coupled "diagonal" block is detected.
  Eigen::MatrixXd H = Eigen::MatrixXd::Identity(20, 20);
  H(0, 1) = H(1, 0) = 0.1;
  EXPECT_FALSE(blockCovariance(H, 15, 5, 4).ok());
}

}  // namespace
}  // namespace msvio
