#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "imu/analytic_trajectory.h"
#include "msvio/core/so3.h"
#include "msvio/imu/preintegrator.h"

namespace msvio {
namespace {

using test::AnalyticTrajectory;
using test::randVec;
using test::toSci;

// Non-trivial intrinsics: L_a lower triangular, L_w full, both near identity (3.10).
void randomIntrinsics(std::mt19937& rng, Eigen::Matrix3d* L_a, Eigen::Matrix3d* L_w) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  *L_a = Eigen::Matrix3d::Identity();
  *L_w = Eigen::Matrix3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      if (c <= r) (*L_a)(r, c) += 0.02 * u(rng);
      (*L_w)(r, c) += 0.02 * u(rng);
    }
  }
}

struct TruthDelta {
  Eigen::Vector3d alpha, beta;
  Eigen::Quaterniond gamma;
};

// (3.31)-(3.33) evaluated on the analytic trajectory.
TruthDelta truthDelta(const AnalyticTrajectory& tr, double t0, double t1) {
  const double T = t1 - t0;
  const Eigen::Matrix3d Ri = tr.R(t0);
  TruthDelta d;
  d.alpha = Ri.transpose() * (tr.p(t1) - tr.p(t0) - tr.v(t0) * T - 0.5 * tr.g * T * T);
  d.beta = Ri.transpose() * (tr.v(t1) - tr.v(t0) - tr.g * T);
  d.gamma = Eigen::Quaterniond(Ri.transpose() * tr.R(t1)).normalized();
  return d;
}

Preintegrator integrate(const ImuOptions& opt, const std::vector<ImuSample>& s, const Eigen::Vector3d& b_a,
                        const Eigen::Vector3d& b_w) {
  Preintegrator pre(opt, b_a, b_w);
  pre.start(s.front());
  for (size_t k = 1; k < s.size(); ++k) EXPECT_TRUE(pre.addSample(s[k]).ok());
  return pre;
}

struct Errors {
  double alpha, beta, theta;
};

Errors noiseFreeErrors(double rate_hz, const Eigen::Matrix3d& L_a, const Eigen::Matrix3d& L_w) {
  const AnalyticTrajectory tr;
  const Eigen::Vector3d b_a(0.1, -0.2, 0.15), b_w(0.01, -0.02, 0.005);
  const double t0 = 0.3, t1 = 0.8;
  ImuOptions opt;
  opt.L_a = L_a;
  opt.L_w = L_w;
  const auto samples = tr.samples(t0, t1, rate_hz, b_a, b_w, L_a, L_w);
  const Preintegrator pre = integrate(opt, samples, b_a, b_w);
  const TruthDelta truth = truthDelta(tr, t0, t1);
  EXPECT_NEAR(pre.deltaT(), t1 - t0, 1e-12);
  return {(pre.delta().alpha - truth.alpha).norm(), (pre.delta().beta - truth.beta).norm(),
          logQuat(Eigen::Quaterniond(truth.gamma.conjugate() * pre.delta().gamma)).norm()};
}

// On a noise-free analytic trajectory the midpoint (trapezoid) scheme is second order: the global
// error over T is bounded by T Δt² max|d²f/dt²| / 12 per integrated quantity, here (T = 0.5 s,
// |d²f/dt²| ≲ 10 m/s^4 and 1 rad/s^3) below 1e-5 at 200 Hz; halving Δt divides it by ~4.
TEST(Preintegrator, NoiseFreeAnalyticTrajectoryMatchesTruth) {
  std::mt19937 rng(3);
  Eigen::Matrix3d L_a, L_w;
  randomIntrinsics(rng, &L_a, &L_w);
  const Errors e200 = noiseFreeErrors(200.0, L_a, L_w);
  const Errors e400 = noiseFreeErrors(400.0, L_a, L_w);
  EXPECT_LT(e200.alpha, 1e-5);
  EXPECT_LT(e200.beta, 1e-5);
  EXPECT_LT(e200.theta, 1e-6);
  // Second-order convergence.
  EXPECT_NEAR(e200.beta / e400.beta, 4.0, 0.6);
  EXPECT_NEAR(e200.theta / e400.theta, 4.0, 0.6);
  EXPECT_NEAR(e200.alpha / e400.alpha, 4.0, 0.8);
}

// ∂(α, β, θ)/∂(b_a, b_ω) (3.63, 3.69-3.71) against central differences of a full re-integration.
TEST(Preintegrator, BiasJacobianMatchesNumericReintegration) {
  std::mt19937 rng(11);
  double worst = 0.0;
  for (int trial = 0; trial < 60; ++trial) {
    const AnalyticTrajectory tr = AnalyticTrajectory::random(rng);
    ImuOptions opt;
    randomIntrinsics(rng, &opt.L_a, &opt.L_w);
    const Eigen::Vector3d b_a = randVec(rng, 0.2), b_w = randVec(rng, 0.02);
    const auto samples = tr.samples(0.1, 0.1 + 0.05 + 0.002 * trial, 200.0, Eigen::Vector3d::Zero(),
                                    Eigen::Vector3d::Zero(), opt.L_a, opt.L_w);
    const Preintegrator pre = integrate(opt, samples, b_a, b_w);
    Eigen::Matrix<double, 9, 6> J_num;
    const double h = 1e-6;
    for (int c = 0; c < 6; ++c) {
      Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
      d[c] = h;
      const Preintegrator pp = integrate(opt, samples, b_a + d.head<3>(), b_w + d.tail<3>());
      const Preintegrator pm = integrate(opt, samples, b_a - d.head<3>(), b_w - d.tail<3>());
      J_num.block<3, 1>(0, c) = (pp.delta().alpha - pm.delta().alpha) / (2 * h);
      J_num.block<3, 1>(3, c) = (pp.delta().beta - pm.delta().beta) / (2 * h);
      J_num.block<3, 1>(6, c) =
          (logQuat(Eigen::Quaterniond(pre.delta().gamma.conjugate() * pp.delta().gamma)) -
           logQuat(Eigen::Quaterniond(pre.delta().gamma.conjugate() * pm.delta().gamma))) /
          (2 * h);
    }
    const double err = (J_num - pre.biasJacobian()).norm() / pre.biasJacobian().norm();
    worst = std::max(worst, err);
    EXPECT_LT(err, 1e-6) << "trial " << trial;
    EXPECT_EQ((pre.biasJacobian().block<3, 3>(6, 0).norm()), 0.0);  // J_θba = 0 (3.71)
  }
  RecordProperty("worst_relative_error", toSci(worst));
}

// F and G of one midpoint step (B.32-B.49), with the intrinsics columns (B.76-B.81), against
// central differences of the step itself.
TEST(Preintegrator, StepJacobiansMatchNumericDifferentiation) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 60; ++trial) {
    ImuDelta x;
    x.alpha = randVec(rng, 1.0);
    x.beta = randVec(rng, 2.0);
    x.gamma = expQuat(randVec(rng, 2.0));
    ImuSample s0, s1;
    s0.acc = randVec(rng, 10.0);
    s1.acc = randVec(rng, 10.0);
    s0.gyro = randVec(rng, 3.0);
    s1.gyro = randVec(rng, 3.0);
    const double dt = (trial % 2 == 0) ? 0.005 : 0.05;  // large steps too: F is exact, not O(Δt)
    const Eigen::Vector3d b_a = randVec(rng, 0.3), b_w = randVec(rng, 0.05);
    Eigen::Matrix3d L_a, L_w;
    randomIntrinsics(rng, &L_a, &L_w);
    ImuDelta y;
    MidpointStepJacobians jac;
    midpointStep(x, s0, s1, dt, b_a, b_w, L_a, L_w, &y, &jac);

    // Output error [δα δβ δθ] of a perturbed step relative to the nominal output.
    auto outErr = [&](const ImuDelta& yp) {
      Eigen::Matrix<double, 9, 1> e;
      e << yp.alpha - y.alpha, yp.beta - y.beta, logQuat(Eigen::Quaterniond(y.gamma.conjugate() * yp.gamma));
      return e;
    };
    // Perturbation of [δα δβ δθ δb_a δb_ω n_a n_ω δl_a δl_ω] (36); noise enters as â − n_a,
    // ω̂ − n_ω, the intrinsics as L_a + δL_a, L_ω + δL_ω (B.52-B.53).
    using Perturbation = Eigen::Matrix<double, 36, 1>;
    auto perturbed = [&](const Perturbation& d) {
      ImuDelta xp = x;
      xp.alpha += d.segment<3>(0);
      xp.beta += d.segment<3>(3);
      xp.gamma = x.gamma * expQuat(Eigen::Vector3d(d.segment<3>(6)));
      ImuSample p0 = s0, p1 = s1;
      p0.acc -= d.segment<3>(15);
      p1.acc -= d.segment<3>(15);
      p0.gyro -= d.segment<3>(18);
      p1.gyro -= d.segment<3>(18);
      ImuDelta yp;
      const Eigen::Matrix3d La = L_a + accIntrinsicsMatrix(d.segment<6>(21));
      const Eigen::Matrix3d Lw = L_w + gyroIntrinsicsMatrix(d.segment<9>(27));
      midpointStep(xp, p0, p1, dt, b_a + d.segment<3>(9), b_w + d.segment<3>(12), La, Lw, &yp, nullptr);
      return outErr(yp);
    };
    Eigen::Matrix<double, 9, 36> J_num;
    const double h = 1e-6;
    for (int c = 0; c < 36; ++c) {
      Perturbation d = Perturbation::Zero();
      d[c] = h;
      J_num.col(c) = (perturbed(d) - perturbed(-d)) / (2 * h);
    }
    Eigen::Matrix<double, 9, 36> J_an;
    J_an << jac.A, jac.B, jac.G_na, jac.G_nw, jac.B_l;
    EXPECT_LT((J_num - J_an).norm(), 1e-7 * (1.0 + J_an.norm())) << "trial " << trial << "\n"
                                                                   << J_num - J_an;
  }
}

// The blockwise covariance / Jacobian propagation equals the dense (3.63)-(3.65) recursion with the
// 15×15 F and 15×12 G of every step.
TEST(Preintegrator, BlockwisePropagationEqualsDenseRecursion) {
  std::mt19937 rng(13);
  for (int trial = 0; trial < 10; ++trial) {
    const AnalyticTrajectory tr = AnalyticTrajectory::random(rng);
    ImuOptions opt;
    randomIntrinsics(rng, &opt.L_a, &opt.L_w);
    const Eigen::Vector3d b_a = randVec(rng, 0.2), b_w = randVec(rng, 0.02);
    const auto samples = tr.samples(0.0, 0.2, 200.0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
    const Preintegrator pre = integrate(opt, samples, b_a, b_w);
    Matrix15d P = Matrix15d::Zero(), J = Matrix15d::Identity();
    ImuDelta x;
    for (size_t k = 1; k < samples.size(); ++k) {
      const double dt = toSec(samples[k].t_ns - samples[k - 1].t_ns);
      MidpointStepJacobians jac;
      ImuDelta y;
      midpointStep(x, samples[k - 1], samples[k], dt, b_a, b_w, opt.L_a, opt.L_w, &y, &jac);
      x = y;
      Matrix15d F = Matrix15d::Identity();
      F.topLeftCorner<9, 9>() = jac.A;
      F.topRightCorner<9, 6>() = jac.B;
      Eigen::Matrix<double, 15, 12> G = Eigen::Matrix<double, 15, 12>::Zero();
      G.block<9, 3>(0, 0) = jac.G_na;
      G.block<9, 3>(0, 3) = jac.G_nw;
      G.block<3, 3>(9, 6) = dt * Eigen::Matrix3d::Identity();
      G.block<3, 3>(12, 9) = dt * Eigen::Matrix3d::Identity();
      Eigen::Matrix<double, 12, 1> q;
      q << Eigen::Vector3d::Constant(opt.acc_noise_density * opt.acc_noise_density / dt),
          Eigen::Vector3d::Constant(opt.gyro_noise_density * opt.gyro_noise_density / dt),
          Eigen::Vector3d::Constant(opt.acc_random_walk * opt.acc_random_walk / dt),
          Eigen::Vector3d::Constant(opt.gyro_random_walk * opt.gyro_random_walk / dt);
      P = F * P * F.transpose() + G * q.asDiagonal() * G.transpose();  // (3.64)
      J = F * J;                                                        // (3.63)
    }
    EXPECT_LT((pre.covariance() - P).norm(), 1e-12 * P.norm()) << "trial " << trial;
    EXPECT_LT((pre.biasJacobian() - J.block<9, 6>(0, 9)).norm(), 1e-12 * J.norm()) << "trial " << trial;
    EXPECT_LT((J.block<6, 6>(9, 9) - Eigen::Matrix<double, 6, 6>::Identity()).norm(), 1e-15);
  }
}

// Covariance (3.64) against Monte-Carlo over noisy samples: independent white noise per sample
// with the discrete standard deviation σ/sqrt(Δt) and random-walk biases b_{k+1} = b_k + σ_b sqrt(Δt) ξ.
TEST(Preintegrator, CovarianceMatchesMonteCarlo) {
  const AnalyticTrajectory tr;
  ImuOptions opt;
  opt.acc_noise_density = 0.02;
  opt.gyro_noise_density = 0.002;
  opt.acc_random_walk = 0.05;
  opt.gyro_random_walk = 0.005;
  const double rate = 200.0, dt = 1.0 / rate;
  const Eigen::Vector3d b_a0(0.05, -0.1, 0.08), b_w0(0.01, 0.004, -0.006);
  const auto clean = tr.samples(0.2, 0.7, rate, b_a0, b_w0);
  const Preintegrator ref = integrate(opt, clean, b_a0, b_w0);
  const Matrix15d& P = ref.covariance();

  std::mt19937 rng(2024);
  std::normal_distribution<double> n01(0.0, 1.0);
  auto gauss = [&](double s) { return Eigen::Vector3d(s * n01(rng), s * n01(rng), s * n01(rng)); };
  const int kRuns = 4000;
  Eigen::Matrix<double, 15, Eigen::Dynamic> E(15, kRuns);
  std::vector<ImuSample> noisy = clean;
  for (int r = 0; r < kRuns; ++r) {
    Eigen::Vector3d ba = b_a0, bw = b_w0;
    for (size_t k = 0; k < clean.size(); ++k) {
      if (k > 0) {
        ba += gauss(opt.acc_random_walk * std::sqrt(dt));
        bw += gauss(opt.gyro_random_walk * std::sqrt(dt));
      }
      noisy[k].acc = clean[k].acc - b_a0 + ba + gauss(opt.acc_noise_density / std::sqrt(dt));
      noisy[k].gyro = clean[k].gyro - b_w0 + bw + gauss(opt.gyro_noise_density / std::sqrt(dt));
    }
    const Preintegrator run = integrate(opt, noisy, b_a0, b_w0);
    // δx = x_true − x̄ (3.37)-(3.42): truth is the noise-free integration, x̄ what the noisy data gives.
    E.block<3, 1>(0, r) = ref.delta().alpha - run.delta().alpha;
    E.block<3, 1>(3, r) = ref.delta().beta - run.delta().beta;
    E.block<3, 1>(6, r) = logQuat(Eigen::Quaterniond(run.delta().gamma.conjugate() * ref.delta().gamma));
    E.block<3, 1>(9, r) = ba - b_a0;
    E.block<3, 1>(12, r) = bw - b_w0;
  }
  const Eigen::Matrix<double, 15, 1> mean = E.rowwise().mean();
  const Eigen::Matrix<double, 15, Eigen::Dynamic> C = E.colwise() - mean;
  const Matrix15d P_mc = C * C.transpose() / (kRuns - 1);
  for (int i = 0; i < 15; ++i) {
    EXPECT_NEAR(P_mc(i, i) / P(i, i), 1.0, 0.10) << "diagonal " << i;
    for (int j = 0; j < i; ++j) {
      const double rho = P(i, j) / std::sqrt(P(i, i) * P(j, j));
      const double rho_mc = P_mc(i, j) / std::sqrt(P_mc(i, i) * P_mc(j, j));
      EXPECT_NEAR(rho_mc, rho, 0.07) << "correlation " << i << "," << j;
    }
  }
}

// First-order bias correction (3.77)-(3.79) is accurate to second order in the bias change, and
// re-propagation restores the exact deltas.
TEST(Preintegrator, BiasCorrectionIsSecondOrderAndRepropagationIsExact) {
  std::mt19937 rng(8);
  const AnalyticTrajectory tr = AnalyticTrajectory::random(rng);
  ImuOptions opt;
  const auto samples = tr.samples(0.0, 0.1, 200.0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  const Eigen::Vector3d b_a(0.1, 0.0, -0.1), b_w(0.01, -0.01, 0.0);
  Preintegrator pre = integrate(opt, samples, b_a, b_w);
  const Eigen::Vector3d dba(0.3, -0.2, 0.1), dbw(0.02, 0.03, -0.04);
  double err_prev = 0.0;
  for (double s : {1.0, 0.5}) {
    const Preintegrator exact = integrate(opt, samples, b_a + s * dba, b_w + s * dbw);
    const ImuDelta c = pre.corrected(b_a + s * dba, b_w + s * dbw);
    const double err = (c.alpha - exact.delta().alpha).norm() + (c.beta - exact.delta().beta).norm() +
                       logQuat(Eigen::Quaterniond(exact.delta().gamma.conjugate() * c.gamma)).norm();
    const double err0 = (pre.delta().beta - exact.delta().beta).norm();
    EXPECT_LT(err, 0.02 * err0);  // the correction removes almost all of the first-order change
    if (err_prev > 0.0) {
      EXPECT_NEAR(err_prev / err, 4.0, 0.5);
    }
    err_prev = err;
  }
  EXPECT_FALSE(pre.needsRepropagation(b_a + Eigen::Vector3d(0.05, 0, 0), b_w));
  EXPECT_TRUE(pre.needsRepropagation(b_a, b_w + Eigen::Vector3d(0, 0.02, 0)));
  ASSERT_TRUE(pre.repropagateIfNeeded(b_a + dba, b_w + dbw));
  const Preintegrator exact = integrate(opt, samples, b_a + dba, b_w + dbw);
  EXPECT_LT((pre.delta().alpha - exact.delta().alpha).norm(), 1e-14);
  EXPECT_LT((pre.covariance() - exact.covariance()).norm(), 1e-18);
  EXPECT_LT((pre.biasJacobian() - exact.biasJacobian()).norm(), 1e-14);
  EXPECT_EQ(pre.linearizationAccBias(), b_a + dba);
  EXPECT_FALSE(pre.repropagateIfNeeded(b_a + dba, b_w + dbw));
}

// The vectorizations and operators of B.50-B.58: [a]△ l_a = L_a a, [a]□ l_ω = L_ω a.
TEST(ImuIntrinsics, VectorsAndOperatorsMatchTheMatrices) {
  std::mt19937 rng(2);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::Matrix3d L_a, L_w;
    randomIntrinsics(rng, &L_a, &L_w);
    const Eigen::Vector3d a = randVec(rng, 5.0);
    EXPECT_LT((lowerTriangleOperator(a) * accIntrinsicsVector(L_a) - L_a * a).norm(), 1e-14);  // (B.57)
    EXPECT_LT((rowMajorOperator(a) * gyroIntrinsicsVector(L_w) - L_w * a).norm(), 1e-14);      // (B.58)
    EXPECT_EQ(accIntrinsicsMatrix(accIntrinsicsVector(L_a)), L_a);
    EXPECT_EQ(gyroIntrinsicsMatrix(gyroIntrinsicsVector(L_w)), L_w);
    const ImuIntrinsicsVector x =
        intrinsicsCorrection(L_a, L_w, Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Identity());
    Eigen::Matrix3d La, Lw;
    applyIntrinsicsCorrection(Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Identity(), x, &La, &Lw);
    EXPECT_LT((La - L_a).norm() + (Lw - L_w).norm(), 1e-15);
  }
  Eigen::Matrix3d A, W;
  A << 1, 0, 0, 2, 3, 0, 4, 5, 6;
  W << 1, 2, 3, 4, 5, 6, 7, 8, 9;
  Eigen::Matrix<double, 6, 1> la;
  Eigen::Matrix<double, 9, 1> lw;
  la << 1, 2, 3, 4, 5, 6;
  lw << 1, 2, 3, 4, 5, 6, 7, 8, 9;
  EXPECT_EQ(accIntrinsicsVector(A), la);   // row-major (B.50)
  EXPECT_EQ(gyroIntrinsicsVector(W), lw);  // (B.51)
}

// The deltas at intrinsics L_a + δL_a, L_ω + δL_ω, integrated from scratch.
ImuDelta reintegrated(const ImuOptions& opt, const std::vector<ImuSample>& samples,
                      const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_w, const ImuIntrinsicsVector& dl) {
  ImuOptions o = opt;
  applyIntrinsicsCorrection(opt.L_a, opt.L_w, dl, &o.L_a, &o.L_w);
  return integrate(o, samples, b_a, b_w).delta();
}

Eigen::Matrix<double, 9, 1> deltaDifference(const ImuDelta& a, const ImuDelta& b) {
  Eigen::Matrix<double, 9, 1> e;
  e << a.alpha - b.alpha, a.beta - b.beta, logQuat(Eigen::Quaterniond(b.gamma.conjugate() * a.gamma));
  return e;
}

// ∂(α, β, γ)/∂(l_a, l_ω) (B.82-B.85) against central differences of re-integrating the samples
// with perturbed L_a, L_ω; α and β are exactly linear in l_a, γ is not in l_ω (second-order
// remainder), and re-propagating at new intrinsics equals integrating at them.
TEST(Preintegrator, IntrinsicsJacobianMatchesReintegrationWithPerturbedIntrinsics) {
  std::mt19937 rng(17);
  double worst = 0.0;
  for (int trial = 0; trial < 60; ++trial) {
    const AnalyticTrajectory tr = AnalyticTrajectory::random(rng);
    ImuOptions opt;
    opt.intrinsics_jacobians = ImuIntrinsicsEstimation::kFull;
    randomIntrinsics(rng, &opt.L_a, &opt.L_w);
    const Eigen::Vector3d b_a = randVec(rng, 0.2), b_w = randVec(rng, 0.02);
    const auto samples = tr.samples(0.1, 0.1 + 0.05 + 0.004 * trial, 200.0, b_a, b_w, opt.L_a, opt.L_w);
    const Preintegrator pre = integrate(opt, samples, b_a, b_w);
    Preintegrator::IntrinsicsJacobian J_num;
    const double h = 1e-6;
    for (int c = 0; c < kImuIntrinsicsDim; ++c) {
      ImuIntrinsicsVector d = ImuIntrinsicsVector::Zero();
      d[c] = h;
      J_num.col(c) = (deltaDifference(reintegrated(opt, samples, b_a, b_w, d), pre.delta()) -
                      deltaDifference(reintegrated(opt, samples, b_a, b_w, -d), pre.delta())) /
                     (2 * h);
    }
    const Preintegrator::IntrinsicsJacobian& J = pre.intrinsicsJacobian();
    const double err = (J_num - J).norm() / std::max(1.0, J.norm());
    worst = std::max(worst, err);
    EXPECT_LT(err, 1e-7) << "trial " << trial << "\n" << J_num - J;
    EXPECT_EQ((J.block<3, 6>(6, 0).norm()), 0.0);  // J_θla = 0 (B.85)
    // Linear in l_a: the first-order correction is the re-integration.
    ImuIntrinsicsVector dl = ImuIntrinsicsVector::Zero();
    dl.head<3>() = randVec(rng, 0.01);
    dl.segment<3>(3) = randVec(rng, 0.01);
    const Eigen::Matrix<double, 9, 1> lin = J * dl;
    const Eigen::Matrix<double, 9, 1> exact =
        deltaDifference(reintegrated(opt, samples, b_a, b_w, dl), pre.delta());
    EXPECT_LT((lin - exact).norm(), 1e-12 * (1.0 + exact.norm())) << "trial " << trial;
    EXPECT_GT(exact.head<6>().norm(), 1e-4);
  }
  RecordProperty("worst_relative_error", toSci(worst));
}

TEST(Preintegrator, GyroIntrinsicsCorrectionIsSecondOrderAndRepropagationIsExact) {
  std::mt19937 rng(23);
  const AnalyticTrajectory tr = AnalyticTrajectory::random(rng);
  ImuOptions opt;
  opt.intrinsics_jacobians = ImuIntrinsicsEstimation::kFull;
  const Eigen::Vector3d b_a(0.1, 0.0, -0.1), b_w(0.01, -0.01, 0.0);
  const auto samples = tr.samples(0.0, 0.3, 200.0, b_a, b_w);
  Preintegrator pre = integrate(opt, samples, b_a, b_w);
  // 1 % scale and 0.5° misalignment on both sensors (the test error).
  ImuIntrinsicsVector dl;
  dl << 0.01, 0.0087, -0.01, -0.0087, 0.0087, 0.01, 0.01, 0.0087, -0.0087, -0.0087, -0.01, 0.0087, 0.0087,
      -0.0087, 0.01;
  double err_prev = 0.0;
  for (double s : {1.0, 0.5}) {
    const Eigen::Matrix<double, 9, 1> exact =
        deltaDifference(reintegrated(opt, samples, b_a, b_w, s * dl), pre.delta());
    const Eigen::Matrix<double, 9, 1> err = pre.intrinsicsJacobian() * (s * dl) - exact;
    EXPECT_LT(err.norm(), 0.02 * exact.norm());  // the correction removes almost all of the change
    if (err_prev > 0.0) {
      EXPECT_NEAR(err_prev / err.norm(), 4.0, 0.5);
    }
    std::printf("scale %.1f: delta change %.3e, first-order remainder %.3e\n", s, exact.norm(), err.norm());
    err_prev = err.norm();
  }
  Eigen::Matrix3d L_a, L_w;
  applyIntrinsicsCorrection(opt.L_a, opt.L_w, dl, &L_a, &L_w);
  Eigen::Matrix3d L_w_small = opt.L_w;
  L_w_small(0, 1) += 0.5 * opt.repropagate_intrinsics_threshold;
  EXPECT_FALSE(pre.needsRepropagation(b_a, b_w, opt.L_a, L_w_small));
  EXPECT_TRUE(pre.needsRepropagation(b_a, b_w, L_a, opt.L_w));
  EXPECT_TRUE(pre.needsRepropagation(b_a, b_w, opt.L_a, L_w));
  ASSERT_TRUE(pre.repropagateIfNeeded(b_a, b_w, L_a, L_w));
  ImuOptions at = opt;
  at.L_a = L_a;
  at.L_w = L_w;
  const Preintegrator fresh = integrate(at, samples, b_a, b_w);
  EXPECT_EQ(pre.delta().alpha, fresh.delta().alpha);
  EXPECT_EQ(pre.covariance(), fresh.covariance());
  EXPECT_EQ(pre.intrinsicsJacobian(), fresh.intrinsicsJacobian());
  EXPECT_EQ(pre.linearizationGyroIntrinsics(), L_w);
  EXPECT_FALSE(pre.repropagateIfNeeded(b_a, b_w, L_a, L_w));
}

// The intrinsics Jacobians are propagated only when asked for (ImuOptions::intrinsics_jacobians):
// without them the deltas, the covariance and the bias Jacobian are the same, bit for bit.
TEST(Preintegrator, IntrinsicsJacobiansOnlyWhenAskedAndNothingElseChanges) {
  std::mt19937 rng(29);
  const AnalyticTrajectory tr = AnalyticTrajectory::random(rng);
  const Eigen::Vector3d b_a(0.1, 0.0, -0.1), b_w(0.01, -0.01, 0.0);
  const auto samples = tr.samples(0.0, 0.2, 200.0, b_a, b_w);
  ImuOptions none, scale, full;
  scale.intrinsics_jacobians = ImuIntrinsicsEstimation::kAccScale;
  full.intrinsics_jacobians = ImuIntrinsicsEstimation::kFull;
  const Preintegrator a = integrate(none, samples, b_a, b_w), b = integrate(scale, samples, b_a, b_w),
                      c = integrate(full, samples, b_a, b_w);
  for (const Preintegrator* p : {&b, &c}) {
    EXPECT_EQ(p->delta().alpha, a.delta().alpha);
    EXPECT_EQ(p->delta().gamma.coeffs(), a.delta().gamma.coeffs());
    EXPECT_EQ(p->covariance(), a.covariance());
    EXPECT_EQ(p->biasJacobian(), a.biasJacobian());
  }
  EXPECT_EQ(a.accScaleJacobian().norm(), 0.0);
  EXPECT_EQ(a.intrinsicsJacobian().norm(), 0.0);
  EXPECT_GT(b.accScaleJacobian().norm(), 1e-4);
  EXPECT_EQ(b.intrinsicsJacobian().norm(), 0.0);
  EXPECT_EQ(c.accScaleJacobian().norm(), 0.0);
  EXPECT_GT(c.intrinsicsJacobian().norm(), 1e-4);
}

// An interval whose ends fall between samples: boundary samples are interpolated.
TEST(Preintegrator, IntervalBetweenSamplesUsesInterpolatedBoundaries) {
  const AnalyticTrajectory tr;
  ImuOptions opt;
  const Eigen::Vector3d b_a(0.02, 0.03, -0.01), b_w(0.001, 0.002, 0.003);
  const auto buffer = tr.samples(0.0, 1.0, 200.0, b_a, b_w);
  const Timestamp t0 = fromSec(0.2021), t1 = fromSec(0.6037);
  auto pre = Preintegrator::fromBuffer(opt, buffer, t0, t1, b_a, b_w);
  ASSERT_TRUE(pre.ok()) << pre.status().message();
  EXPECT_EQ(pre->startTime(), t0);
  EXPECT_EQ(pre->endTime(), t1);
  EXPECT_NEAR(pre->deltaT(), toSec(t1 - t0), 1e-12);
  EXPECT_EQ(pre->numSteps(), 81);  // 80 whole-grid samples inside plus two partial steps
  const TruthDelta truth = truthDelta(tr, toSec(t0), toSec(t1));
  // Linear interpolation of a, ω adds an O(Δt²) error of the same order as the midpoint scheme.
  EXPECT_LT((pre->delta().beta - truth.beta).norm(), 2e-5);
  EXPECT_LT((pre->delta().alpha - truth.alpha).norm(), 1e-5);
  EXPECT_LT(logQuat(Eigen::Quaterniond(truth.gamma.conjugate() * pre->delta().gamma)).norm(), 2e-6);
  // Exactly on grid points: no interpolation, identical to feeding the samples.
  auto on_grid = Preintegrator::fromBuffer(opt, buffer, buffer[10].t_ns, buffer[30].t_ns, b_a, b_w);
  ASSERT_TRUE(on_grid.ok());
  const std::vector<ImuSample> sub(buffer.begin() + 10, buffer.begin() + 31);
  const Preintegrator direct = integrate(opt, sub, b_a, b_w);
  EXPECT_EQ(on_grid->numSteps(), 20);
  EXPECT_LT((on_grid->delta().alpha - direct.delta().alpha).norm(), 1e-15);
  // Uncovered intervals are rejected.
  EXPECT_FALSE(Preintegrator::fromBuffer(opt, buffer, fromSec(0.5), fromSec(1.2), b_a, b_w).ok());
  EXPECT_FALSE(Preintegrator::fromBuffer(opt, buffer, fromSec(0.5), fromSec(0.4), b_a, b_w).ok());
}

TEST(Preintegrator, RejectsOutOfOrderSamples) {
  ImuOptions opt;
  Preintegrator pre(opt, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  ImuSample s;
  s.t_ns = 1000;
  pre.start(s);
  s.t_ns = 500;
  EXPECT_FALSE(pre.addSample(s).ok());
  s.t_ns = 1000;
  EXPECT_TRUE(pre.addSample(s).ok());  // duplicate stamp: ignored
  EXPECT_EQ(pre.numSteps(), 0);
}

TEST(ImuOptions, ValidatesIntrinsics) {
  ImuOptions opt;
  EXPECT_TRUE(validateOptions(opt).ok());
  opt.L_a(0, 2) = 0.01;
  EXPECT_FALSE(validateOptions(opt).ok());
  opt.L_a = Eigen::Matrix3d::Identity();
  opt.L_w.setZero();
  EXPECT_FALSE(validateOptions(opt).ok());
  opt.L_w = Eigen::Matrix3d::Identity();
  opt.acc_noise_density = -1.0;
  const Status st = validateOptions(opt);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("acc_noise_density"), std::string::npos);
}

}  // namespace
}  // namespace msvio
