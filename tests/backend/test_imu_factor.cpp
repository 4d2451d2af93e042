#include <cstdio>
#include <random>
#include <sstream>
#include <string>

#include <ceres/autodiff_cost_function.h>
#include <gtest/gtest.h>

#include "backend/jacobian_check.h"
#include "imu/analytic_trajectory.h"
#include "msvio/backend/factors/imu_factor.h"
#include "msvio/core/so3.h"

namespace msvio {
namespace {

using test::AnalyticTrajectory;
using test::randVec;
using test::toSci;

// Autodiff oracle: the same residual (3.82)-(3.87), written once more with Jets.
struct ImuResidualTwin {
  ImuDelta delta;
  Preintegrator::BiasJacobian J;
  Eigen::Vector3d ba0, bw0, g;
  double dt;
  Matrix15d S;

  template <typename T>
  bool operator()(const T* pose_i, const T* sb_i, const T* pose_j, const T* sb_j, T* res) const {
    using V3 = Eigen::Matrix<T, 3, 1>;
    Eigen::Map<const V3> p_i(pose_i), p_j(pose_j), v_i(sb_i), ba_i(sb_i + 3), bw_i(sb_i + 6), v_j(sb_j),
        ba_j(sb_j + 3), bw_j(sb_j + 6);
    const Eigen::Quaternion<T> q_i = Eigen::Map<const Eigen::Quaternion<T>>(pose_i + 3).normalized();
    const Eigen::Quaternion<T> q_j = Eigen::Map<const Eigen::Quaternion<T>>(pose_j + 3).normalized();
    const V3 dba = ba_i - ba0.cast<T>(), dbw = bw_i - bw0.cast<T>();
    const Eigen::Matrix<T, 9, 6> Jt = J.cast<T>();
    const V3 alpha = delta.alpha.cast<T>() + Jt.template block<3, 3>(0, 0) * dba + Jt.template block<3, 3>(0, 3) * dbw;
    const V3 beta = delta.beta.cast<T>() + Jt.template block<3, 3>(3, 0) * dba + Jt.template block<3, 3>(3, 3) * dbw;
    const V3 phi = Jt.template block<3, 3>(6, 3) * dbw;
    const Eigen::Quaternion<T> gamma = delta.gamma.cast<T>() * expQuat(phi);
    const T Tdt(dt);
    const V3 gT = g.cast<T>();
    Eigen::Matrix<T, 15, 1> r;
    r.template segment<3>(0) = q_i.conjugate() * (p_j - p_i - v_i * Tdt - T(0.5) * gT * Tdt * Tdt) - alpha;
    r.template segment<3>(3) = q_i.conjugate() * (v_j - v_i - gT * Tdt) - beta;
    r.template segment<3>(6) = logQuat(Eigen::Quaternion<T>(gamma.conjugate() * q_i.conjugate() * q_j));
    r.template segment<3>(9) = ba_j - ba_i;
    r.template segment<3>(12) = bw_j - bw_i;
    Eigen::Map<Eigen::Matrix<T, 15, 1>> out(res);
    out = S.cast<T>() * r;
    return true;
  }
};

struct Case {
  Preintegrator pre;
  std::vector<std::vector<double>> x;  // pose_i, sb_i, pose_j, sb_j
};

Case randomCase(std::mt19937& rng, double perturb,
                ImuIntrinsicsEstimation intrinsics = ImuIntrinsicsEstimation::kNone) {
  const AnalyticTrajectory tr = AnalyticTrajectory::random(rng);
  ImuOptions opt;
  opt.intrinsics_jacobians = intrinsics;
  std::uniform_real_distribution<double> u(0.0, 5.0);
  const double t0 = u(rng), t1 = t0 + 0.1;
  const Eigen::Vector3d ba_lin = randVec(rng, 0.1), bw_lin = randVec(rng, 0.01);
  const auto samples = tr.samples(t0, t1, 200.0, ba_lin, bw_lin);
  Preintegrator pre(opt, ba_lin, bw_lin);
  pre.start(samples.front());
  for (size_t k = 1; k < samples.size(); ++k) EXPECT_TRUE(pre.addSample(samples[k]).ok());
  auto pose = [&](double t) {
    const Eigen::Vector3d p = tr.p(t) + randVec(rng, perturb);
    const Eigen::Quaterniond q = tr.q(t) * expQuat(randVec(rng, perturb));
    return std::vector<double>{p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()};
  };
  auto sb = [&](double t) {
    const Eigen::Vector3d v = tr.v(t) + randVec(rng, perturb);
    const Eigen::Vector3d ba = ba_lin + randVec(rng, perturb), bw = bw_lin + randVec(rng, 0.1 * perturb);
    return std::vector<double>{v.x(), v.y(), v.z(), ba.x(), ba.y(), ba.z(), bw.x(), bw.y(), bw.z()};
  };
  Case c{pre, {pose(t0), sb(t0), pose(t1), sb(t1)}};
  return c;
}

const std::vector<BlockManifold> kKinds = {BlockManifold::kPose, BlockManifold::kEuclidean, BlockManifold::kPose,
                                           BlockManifold::kEuclidean};

TEST(ImuFactor, ZeroResidualAtTruthWithLinearizationBiases) {
  std::mt19937 rng(7);
  Case c = randomCase(rng, 0.0);
  // With unperturbed states the biases equal the linearization point; residual = integration error.
  auto f = ImuFactor::create(c.pre, Eigen::Vector3d(0, 0, -9.81));
  ASSERT_TRUE(f.ok());
  std::vector<const double*> p;
  for (auto& b : c.x) p.push_back(b.data());
  const Eigen::Matrix<double, 15, 1> r = (*f)->unweightedResidual(p.data());
  EXPECT_LT(r.head<9>().norm(), 1e-5);
  EXPECT_LT(r.tail<6>().norm(), 1e-15);
  // S^T S = P^-1.
  const Matrix15d I = (*f)->sqrtInformation().transpose() * (*f)->sqrtInformation() * c.pre.covariance();
  EXPECT_LT((I - Matrix15d::Identity()).norm(), 1e-6);
}

TEST(ImuFactor, JacobiansMatchAutodiffAndCentralDifferences) {
  std::mt19937 rng(42);
  double worst_ad = 0.0, worst_nd = 0.0;
  for (int trial = 0; trial < 60; ++trial) {
    Case c = randomCase(rng, trial < 30 ? 0.05 : 0.3);
    const Eigen::Vector3d g(0, 0, -9.81);
    auto f = ImuFactor::create(c.pre, g);
    ASSERT_TRUE(f.ok()) << f.status().message();
    auto* twin = new ImuResidualTwin{c.pre.delta(), c.pre.biasJacobian(), c.pre.linearizationAccBias(),
                                     c.pre.linearizationGyroBias(), g, c.pre.deltaT(), (*f)->sqrtInformation()};
    ceres::AutoDiffCostFunction<ImuResidualTwin, 15, 7, 9, 7, 9> ad(twin);
    test::JacobianErrors e;
    EXPECT_FACTOR_JACOBIANS(**f, &ad, c.x, kKinds, {1e-5, 1e-9, 1e-9, 1e-6}, &e) << "trial " << trial;
    worst_ad = std::max(worst_ad, e.oracle);
    worst_nd = std::max(worst_nd, e.numeric);
  }
  RecordProperty("worst_autodiff", toSci(worst_ad));
  RecordProperty("worst_numeric", toSci(worst_nd));
}

// The accelerometer-scale block (B.3, diagonal part): Jacobians against central differences, and
// the first-order correction against re-integrating the samples with the scaled L_a (the deltas
// are linear in the scale, so only the tiny s × bias-correction cross term differs).
TEST(ImuFactor, AccelerometerScaleBlockIsExactAndItsJacobianMatchesCentralDifferences) {
  std::mt19937 rng(11);
  const Eigen::Vector3d g(0, 0, -9.81);
  std::vector<BlockManifold> kinds = kKinds;
  kinds.push_back(BlockManifold::kEuclidean);
  for (int trial = 0; trial < 40; ++trial) {
    Case c = randomCase(rng, trial < 20 ? 0.05 : 0.3, ImuIntrinsicsEstimation::kAccScale);
    auto f = ImuFactor::create(c.pre, g, ImuIntrinsicsEstimation::kAccScale);
    ASSERT_TRUE(f.ok()) << f.status().message();
    ASSERT_EQ((*f)->parameter_block_sizes().size(), 5u);
    const Eigen::Vector3d s = randVec(rng, 0.03);
    std::vector<std::vector<double>> x = c.x;
    x.push_back({s.x(), s.y(), s.z()});
    EXPECT_FACTOR_JACOBIANS(**f, nullptr, x, kinds, {1e-5, 1e-9, 1e-9, 1e-6}) << "trial " << trial;
    // Re-integrated with L_a' = (I + diag(s)) L_a at the linearization biases.
    ImuOptions scaled = c.pre.options();
    scaled.L_a = (Eigen::Matrix3d::Identity() + Eigen::Matrix3d(s.asDiagonal())) * scaled.L_a;
    Preintegrator re(scaled, c.pre.linearizationAccBias(), c.pre.linearizationGyroBias());
    re.start(c.pre.samples().front());
    for (size_t k = 1; k < c.pre.samples().size(); ++k) ASSERT_TRUE(re.addSample(c.pre.samples()[k]).ok());
    const Eigen::Matrix<double, 6, 3>& J = c.pre.accScaleJacobian();
    EXPECT_LT((c.pre.delta().alpha + J.topRows<3>() * s - re.delta().alpha).norm(), 1e-12);
    EXPECT_LT((c.pre.delta().beta + J.bottomRows<3>() * s - re.delta().beta).norm(), 1e-12);
    EXPECT_GT((J * s).norm(), 1e-3);  // the scale moves the deltas visibly
    // With s = 0 the factor is the 4-block one.
    auto plain = ImuFactor::create(c.pre, g);
    ASSERT_TRUE(plain.ok());
    const std::vector<double> zero = {0.0, 0.0, 0.0};
    const double* p5[5] = {c.x[0].data(), c.x[1].data(), c.x[2].data(), c.x[3].data(), zero.data()};
    Eigen::Matrix<double, 15, 1> r5, r4;
    ASSERT_TRUE((*f)->Evaluate(p5, r5.data(), nullptr));
    ASSERT_TRUE((*plain)->Evaluate(p5, r4.data(), nullptr));
    EXPECT_EQ(r5, r4);
  }
}

// Autodiff oracle of the full-intrinsics factor (B.88-B.91): ImuResidualTwin's residual with the
// deltas corrected by J_l (x − x̄) as well.
struct ImuIntrinsicsResidualTwin {
  ImuResidualTwin base;
  Preintegrator::IntrinsicsJacobian J_l;
  ImuIntrinsicsVector x_lin;

  template <typename T>
  bool operator()(const T* pose_i, const T* sb_i, const T* pose_j, const T* sb_j, const T* x, T* res) const {
    using V3 = Eigen::Matrix<T, 3, 1>;
    const Eigen::Matrix<T, kImuIntrinsicsDim, 1> dl =
        Eigen::Map<const Eigen::Matrix<T, kImuIntrinsicsDim, 1>>(x) - x_lin.cast<T>();
    const Eigen::Matrix<T, 9, 1> dd = J_l.cast<T>() * dl;
    Eigen::Map<const V3> p_i(pose_i), p_j(pose_j), v_i(sb_i), ba_i(sb_i + 3), bw_i(sb_i + 6), v_j(sb_j),
        ba_j(sb_j + 3), bw_j(sb_j + 6);
    const Eigen::Quaternion<T> q_i = Eigen::Map<const Eigen::Quaternion<T>>(pose_i + 3).normalized();
    const Eigen::Quaternion<T> q_j = Eigen::Map<const Eigen::Quaternion<T>>(pose_j + 3).normalized();
    const V3 dba = ba_i - base.ba0.cast<T>(), dbw = bw_i - base.bw0.cast<T>();
    const Eigen::Matrix<T, 9, 6> Jb = base.J.cast<T>();
    const V3 alpha = base.delta.alpha.cast<T>() + Jb.template block<3, 3>(0, 0) * dba +
                     Jb.template block<3, 3>(0, 3) * dbw + dd.template segment<3>(0);
    const V3 beta = base.delta.beta.cast<T>() + Jb.template block<3, 3>(3, 0) * dba +
                    Jb.template block<3, 3>(3, 3) * dbw + dd.template segment<3>(3);
    const V3 phi = Jb.template block<3, 3>(6, 3) * dbw + dd.template segment<3>(6);
    const Eigen::Quaternion<T> gamma = base.delta.gamma.cast<T>() * expQuat(phi);
    const T Tdt(base.dt);
    const V3 gT = base.g.cast<T>();
    Eigen::Matrix<T, 15, 1> r;
    r.template segment<3>(0) = q_i.conjugate() * (p_j - p_i - v_i * Tdt - T(0.5) * gT * Tdt * Tdt) - alpha;
    r.template segment<3>(3) = q_i.conjugate() * (v_j - v_i - gT * Tdt) - beta;
    r.template segment<3>(6) = logQuat(Eigen::Quaternion<T>(gamma.conjugate() * q_i.conjugate() * q_j));
    r.template segment<3>(9) = ba_j - ba_i;
    r.template segment<3>(12) = bw_j - bw_i;
    Eigen::Map<Eigen::Matrix<T, 15, 1>> out(res);
    out = base.S.cast<T>() * r;
    return true;
  }
};

ImuIntrinsicsVector randomCorrection(std::mt19937& rng, double scale) {
  ImuIntrinsicsVector x;
  for (int i = 0; i < kImuIntrinsicsDim; i += 3) x.segment<3>(i) = randVec(rng, scale);
  return x;
}

// The full-intrinsics block (B.3.5): Jacobians of all five blocks against the autodiff twin and
// central differences at random states, intrinsics corrections and linearization corrections x̄.
TEST(ImuFactor, FullIntrinsicsBlockJacobiansMatchAutodiffAndCentralDifferences) {
  std::mt19937 rng(13);
  const Eigen::Vector3d g(0, 0, -9.81);
  std::vector<BlockManifold> kinds = kKinds;
  kinds.push_back(BlockManifold::kEuclidean);
  double worst_ad = 0.0, worst_nd = 0.0;
  for (int trial = 0; trial < 60; ++trial) {
    Case c = randomCase(rng, trial < 30 ? 0.05 : 0.3, ImuIntrinsicsEstimation::kFull);
    const ImuIntrinsicsVector x_lin = randomCorrection(rng, 0.01), x = x_lin + randomCorrection(rng, 0.01);
    auto f = ImuFactor::create(c.pre, g, ImuIntrinsicsEstimation::kFull, x_lin);
    ASSERT_TRUE(f.ok()) << f.status().message();
    ASSERT_EQ((*f)->parameter_block_sizes().back(), kImuIntrinsicsDim);
    auto* twin = new ImuIntrinsicsResidualTwin{
        {c.pre.delta(), c.pre.biasJacobian(), c.pre.linearizationAccBias(), c.pre.linearizationGyroBias(), g,
         c.pre.deltaT(), (*f)->sqrtInformation()},
        c.pre.intrinsicsJacobian(),
        x_lin};
    ceres::AutoDiffCostFunction<ImuIntrinsicsResidualTwin, 15, 7, 9, 7, 9, kImuIntrinsicsDim> ad(twin);
    std::vector<std::vector<double>> xs = c.x;
    xs.push_back(test::toVec(x));
    test::JacobianErrors e;
    EXPECT_FACTOR_JACOBIANS(**f, &ad, xs, kinds, {1e-5, 1e-9, 1e-9, 1e-6}, &e) << "trial " << trial;
    worst_ad = std::max(worst_ad, e.oracle);
    worst_nd = std::max(worst_nd, e.numeric);
    // At x = x̄ the factor is the 4-block one.
    auto plain = ImuFactor::create(c.pre, g);
    ASSERT_TRUE(plain.ok());
    const std::vector<double> at_lin = test::toVec(x_lin);
    const double* p5[5] = {c.x[0].data(), c.x[1].data(), c.x[2].data(), c.x[3].data(), at_lin.data()};
    Eigen::Matrix<double, 15, 1> r5, r4;
    ASSERT_TRUE((*f)->Evaluate(p5, r5.data(), nullptr));
    ASSERT_TRUE((*plain)->Evaluate(p5, r4.data(), nullptr));
    EXPECT_EQ(r5, r4);
  }
  RecordProperty("worst_autodiff", toSci(worst_ad));
  RecordProperty("worst_numeric", toSci(worst_nd));
}

// The first-order correction against the factor of a preintegration re-integrated at the
// corrected intrinsics (1 % per entry): what remains of the residual's change is the second-order
// part in the gyroscope correction and the intrinsics × bias-correction cross terms.
TEST(ImuFactor, FullIntrinsicsCorrectionMatchesReintegration) {
  std::mt19937 rng(19);
  const Eigen::Vector3d g(0, 0, -9.81);
  double worst = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    Case c = randomCase(rng, 0.05, ImuIntrinsicsEstimation::kFull);
    const ImuIntrinsicsVector x = randomCorrection(rng, 0.01);
    auto f = ImuFactor::create(c.pre, g, ImuIntrinsicsEstimation::kFull);
    ImuOptions at = c.pre.options();
    applyIntrinsicsCorrection(at.L_a, at.L_w, x, &at.L_a, &at.L_w);
    Preintegrator re(at, c.pre.linearizationAccBias(), c.pre.linearizationGyroBias());
    re.start(c.pre.samples().front());
    for (size_t k = 1; k < c.pre.samples().size(); ++k) ASSERT_TRUE(re.addSample(c.pre.samples()[k]).ok());
    auto exact = ImuFactor::create(re, g, ImuIntrinsicsEstimation::kFull, x);
    ASSERT_TRUE(f.ok() && exact.ok());
    const std::vector<double> xv = test::toVec(x);
    const double* p5[5] = {c.x[0].data(), c.x[1].data(), c.x[2].data(), c.x[3].data(), xv.data()};
    const Eigen::Matrix<double, 15, 1> r = (*f)->unweightedResidual(p5),
                                       r_exact = (*exact)->unweightedResidual(p5);
    const std::vector<double> zero(kImuIntrinsicsDim, 0.0);
    const double* p0[5] = {c.x[0].data(), c.x[1].data(), c.x[2].data(), c.x[3].data(), zero.data()};
    const double first = ((*f)->unweightedResidual(p0) - r_exact).norm(), rest = (r - r_exact).norm();
    worst = std::max(worst, rest / first);
    EXPECT_LT(rest, 0.05 * first) << "trial " << trial;  // measured 2.7 % at most
  }
  std::printf("first-order intrinsics correction: remainder / change of the residual at most %.2e\n", worst);
}

// A model whose Jacobian the preintegration did not propagate is an error, not a zero Jacobian.
TEST(ImuFactor, RejectsAPreintegrationWithoutTheIntrinsicsJacobianItsModelNeeds) {
  std::mt19937 rng(31);
  const Eigen::Vector3d g(0, 0, -9.81);
  Case plain = randomCase(rng, 0.0);
  EXPECT_FALSE(ImuFactor::create(plain.pre, g, ImuIntrinsicsEstimation::kAccScale).ok());
  EXPECT_FALSE(ImuFactor::create(plain.pre, g, ImuIntrinsicsEstimation::kFull).ok());
  Case scale = randomCase(rng, 0.0, ImuIntrinsicsEstimation::kAccScale);
  EXPECT_FALSE(ImuFactor::create(scale.pre, g, ImuIntrinsicsEstimation::kFull).ok());
  EXPECT_TRUE(ImuFactor::create(scale.pre, g, ImuIntrinsicsEstimation::kAccScale).ok());
  EXPECT_TRUE(ImuFactor::create(scale.pre, g).ok());  // the plain factor needs neither
}

TEST(ImuFactor, RejectsEmptyPreintegration) {
  ImuOptions opt;
  Preintegrator pre(opt, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  pre.start(ImuSample{});
  EXPECT_FALSE(ImuFactor::create(pre, Eigen::Vector3d(0, 0, -9.81)).ok());
}

}  // namespace
}  // namespace msvio
