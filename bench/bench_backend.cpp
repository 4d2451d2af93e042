// Back-end benchmarks (issue 4 targets: marginalization <= 2 ms, latest-state covariance <= 1 ms).
#include <memory>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "msvio/backend/covariance.h"
#include "msvio/backend/factors/imu_factor.h"
#include "msvio/backend/factors/reprojection_factor.h"
#include "msvio/backend/marginalization.h"
#include "msvio/core/so3.h"

namespace {

using msvio::BlockManifold;

msvio::Preintegrator makePreintegration() {
  msvio::ImuOptions opt;
  msvio::Preintegrator pre(opt, Eigen::Vector3d(0.01, 0.02, -0.01), Eigen::Vector3d(0.001, 0.0, 0.002));
  for (int k = 0; k <= 20; ++k) {
    msvio::ImuSample s;
    const double t = k * 0.005;
    s.t_ns = static_cast<msvio::Timestamp>(k) * 5'000'000;
    s.acc = Eigen::Vector3d(0.3 * std::sin(t), 0.2 * std::cos(t), 9.81);
    s.gyro = Eigen::Vector3d(0.1, -0.2 * t, 0.3);
    if (k == 0) {
      pre.start(s);
    } else {
      (void)pre.addSample(s);
    }
  }
  return pre;
}

void BM_ImuFactorEvaluate(benchmark::State& state) {
  const auto pre = makePreintegration();
  auto f = msvio::ImuFactor::create(pre, Eigen::Vector3d(0, 0, -9.81));
  double pose_i[7] = {0, 0, 0, 0, 0, 0, 1}, pose_j[7] = {0.05, 0.01, 0, 0.01, 0.02, 0.03, 1};
  double sb_i[9] = {0.5, 0, 0, 0.01, 0.02, -0.01, 0.001, 0, 0.002}, sb_j[9] = {0.5, 0.01, 0, 0, 0, 0, 0, 0, 0};
  Eigen::Map<Eigen::Quaterniond>(pose_j + 3).normalize();
  const double* params[4] = {pose_i, sb_i, pose_j, sb_j};
  double r[15], J0[105], J1[135], J2[105], J3[135];
  double* jac[4] = {J0, J1, J2, J3};
  for (auto _ : state) {
    (*f)->Evaluate(params, r, jac);
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(J3);
  }
}
BENCHMARK(BM_ImuFactorEvaluate)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_ReprojectionFactorEvaluate(benchmark::State& state) {
  msvio::Pose T_bc(Eigen::Quaterniond(0.5, -0.5, 0.5, -0.5), Eigen::Vector3d(0.02, -0.06, 0.01));
  msvio::ReprojectionFactor f(Eigen::Vector2d(0.1, -0.05), Eigen::Vector2d(0.12, -0.04), T_bc, T_bc,
                              msvio::normalizedPlaneSqrtInfo(1.0, 458.0, 457.0));
  double pose_i[7] = {0, 0, 0, 0, 0, 0, 1}, pose_j[7] = {0.05, 0.01, 0, 0.01, 0.02, 0.03, 1}, rho = 0.25;
  Eigen::Map<Eigen::Quaterniond>(pose_j + 3).normalize();
  const double* params[3] = {pose_i, pose_j, &rho};
  double r[2], J0[14], J1[14], J2[2];
  double* jac[3] = {J0, J1, J2};
  for (auto _ : state) {
    f.Evaluate(params, r, jac);
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(J2);
  }
}
BENCHMARK(BM_ReprojectionFactorEvaluate)->Repetitions(5)->ReportAggregatesOnly(true);

// A window of 10 keyframes (pose 7 + speed/bias 9 each) and 150 features, 50 of them anchored in
// the oldest keyframe, each seen by 4 other keyframes. Marginalizing the oldest keyframe: the
// previous prior (over all keyframes), the oldest IMU factor, and the 50 × 4 reprojection factors.
struct Window {
  std::vector<std::vector<double>> poses, sbs;
  std::vector<double> rho;
  std::unique_ptr<msvio::MarginalizationFactor> old_prior;
  std::unique_ptr<msvio::ImuFactor> imu;
  std::vector<std::unique_ptr<msvio::ReprojectionFactor>> reproj;
  std::vector<std::pair<int, int>> reproj_blocks;  // (feature, observing keyframe)
  Window() {
    std::mt19937 rng(1);
    std::normal_distribution<double> n01(0.0, 1.0);
    for (int k = 0; k < 10; ++k) {
      poses.push_back({0.3 * k, 0.05 * k, 0.0, 0.0, 0.0, std::sin(0.01 * k), std::cos(0.01 * k)});
      sbs.push_back({3.0, 0.5, 0.0, 0.01, 0.02, -0.01, 0.001, 0.0, 0.002});
    }
    rho.assign(150, 0.25);
    auto prior = std::make_shared<msvio::MarginalizationPrior>();
    for (int k = 0; k < 10; ++k) {
      prior->blocks.push_back(msvio::makeBlockInfo(poses[k].data(), BlockManifold::kPose));
      prior->blocks.push_back(msvio::makeBlockInfo(sbs[k].data(), BlockManifold::kEuclidean, 9));
      prior->x0.push_back(Eigen::Map<Eigen::VectorXd>(poses[k].data(), 7));
      prior->x0.push_back(Eigen::Map<Eigen::VectorXd>(sbs[k].data(), 9));
    }
    prior->J = Eigen::MatrixXd::NullaryExpr(150, 150, [&]() { return n01(rng); });
    prior->r0 = Eigen::VectorXd::NullaryExpr(150, [&]() { return n01(rng); });
    old_prior = std::make_unique<msvio::MarginalizationFactor>(prior);
    imu = msvio::ImuFactor::create(makePreintegration(), Eigen::Vector3d(0, 0, -9.81)).value();
    msvio::Pose T_bc;
    for (int l = 0; l < 50; ++l) {
      for (int o = 1; o <= 4; ++o) {
        const int kf = 1 + (l + 2 * o) % 9;
        reproj.push_back(std::make_unique<msvio::ReprojectionFactor>(
            Eigen::Vector2d(0.01 * (l % 10), 0.01 * (l / 10)), Eigen::Vector2d(0.01 * (l % 10) - 0.02, 0.01 * (l / 10)),
            T_bc, T_bc, msvio::normalizedPlaneSqrtInfo(1.0, 458.0, 457.0)));
        reproj_blocks.emplace_back(l, kf);
      }
    }
  }
};

void BM_MarginalizeOldestKeyframe(benchmark::State& state) {
  Window w;
  std::unique_ptr<ceres::LossFunction> loss(msvio::makeReprojectionLoss());
  msvio::MarginalizationOptions opt;
  for (auto _ : state) {
    msvio::MarginalizationBuilder b;
    for (int k = 0; k < 10; ++k) {
      b.addParameterBlock(msvio::makeBlockInfo(w.poses[k].data(), BlockManifold::kPose));
      b.addParameterBlock(msvio::makeBlockInfo(w.sbs[k].data(), BlockManifold::kEuclidean, 9));
    }
    for (int l = 0; l < 50; ++l) b.addParameterBlock(msvio::makeBlockInfo(&w.rho[l], BlockManifold::kEuclidean, 1));
    std::vector<const double*> prior_blocks;
    for (int k = 0; k < 10; ++k) {
      prior_blocks.push_back(w.poses[k].data());
      prior_blocks.push_back(w.sbs[k].data());
    }
    (void)b.addResidualBlock(w.old_prior.get(), nullptr, prior_blocks);
    (void)b.addResidualBlock(w.imu.get(), nullptr, {w.poses[0].data(), w.sbs[0].data(), w.poses[1].data(), w.sbs[1].data()});
    for (size_t i = 0; i < w.reproj.size(); ++i) {
      const auto [l, kf] = w.reproj_blocks[i];
      (void)b.addResidualBlock(w.reproj[i].get(), loss.get(), {w.poses[0].data(), w.poses[kf].data(), &w.rho[l]});
    }
    std::vector<const double*> marg = {w.poses[0].data(), w.sbs[0].data()};
    for (int l = 0; l < 50; ++l) marg.push_back(&w.rho[l]);
    auto prior = b.marginalize(marg, opt);
    benchmark::DoNotOptimize(prior);
  }
}
BENCHMARK(BM_MarginalizeOldestKeyframe)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

// Latest-state covariance on a window-structured information matrix: 150 inverse depths (first,
// mutually uncoupled, each seen from 4 keyframes) + 10 keyframes × 15 motion states (chain).
Eigen::MatrixXd windowHessian() {
  std::mt19937 rng(2);
  std::normal_distribution<double> n01(0.0, 1.0);
  const int nd = 150, n = nd + 150;
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(n, n);
  for (int kf = 0; kf + 1 < 10; ++kf) {
    const Eigen::MatrixXd J = Eigen::MatrixXd::NullaryExpr(15, 30, [&]() { return n01(rng); });
    H.block(nd + 15 * kf, nd + 15 * kf, 30, 30) += J.transpose() * J;
  }
  for (int l = 0; l < nd; ++l) {
    for (int o = 0; o < 4; ++o) {
      const int kf = (l + 3 * o) % 10;
      const Eigen::MatrixXd Jo = Eigen::MatrixXd::NullaryExpr(2, 7, [&]() { return n01(rng); });
      std::vector<int> cols = {l};
      for (int c = 0; c < 6; ++c) cols.push_back(nd + 15 * kf + c);
      for (int a = 0; a < 7; ++a) {
        for (int b = 0; b < 7; ++b) H(cols[a], cols[b]) += Jo.col(a).dot(Jo.col(b));
      }
    }
  }
  return H + 1e-6 * Eigen::MatrixXd::Identity(n, n);
}

void BM_LatestStateCovariance(benchmark::State& state) {
  const Eigen::MatrixXd H = windowHessian();
  const int n = static_cast<int>(H.rows());
  const int num_diag = static_cast<int>(state.range(0));
  for (auto _ : state) {
    auto cov = msvio::blockCovariance(H, n - 15, 15, num_diag);
    benchmark::DoNotOptimize(cov);
  }
}
BENCHMARK(BM_LatestStateCovariance)->Arg(150)->Arg(0)->Unit(benchmark::kMicrosecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_FullInverseForComparison(benchmark::State& state) {
  const Eigen::MatrixXd H = windowHessian();
  for (auto _ : state) {
    Eigen::MatrixXd Hi = H.llt().solve(Eigen::MatrixXd::Identity(H.rows(), H.cols()));
    benchmark::DoNotOptimize(Hi);
  }
}
BENCHMARK(BM_FullInverseForComparison)->Unit(benchmark::kMicrosecond)->Repetitions(5)->ReportAggregatesOnly(true);

}  // namespace

namespace {
// The linear-algebra part alone (Schur complement + eigendecomposition), window-sized:
// 65 marginalized (one keyframe + 50 inverse depths) and 135 kept (9 keyframes × 15).
void BM_SchurAndPriorOnly(benchmark::State& state) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n01(0.0, 1.0);
  const int m = 65, k = 135;
  const Eigen::MatrixXd J = Eigen::MatrixXd::NullaryExpr(m + k + 50, m + k, [&]() { return n01(rng); });
  const Eigen::VectorXd r = Eigen::VectorXd::NullaryExpr(m + k + 50, [&]() { return n01(rng); });
  const msvio::LinearSystem sys = msvio::linearSystemFromJacobian(J, r);
  for (auto _ : state) {
    const msvio::LinearSystem red = msvio::schurComplement(sys, m, 1e-8);
    if (state.range(0) == 1) {
      benchmark::DoNotOptimize(msvio::priorFromLinearSystem(red, 1e-8));
    } else {
      benchmark::DoNotOptimize(red);
    }
  }
}
BENCHMARK(BM_SchurAndPriorOnly)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);
}  // namespace
