#include <random>

#include <gtest/gtest.h>

#include "imu/analytic_trajectory.h"
#include "msvio/core/so3.h"
#include "msvio/imu/preintegrator.h"
#include "msvio/imu/propagator.h"
#include "msvio/imu/virtual_imu.h"

namespace msvio {
namespace {

using test::AnalyticTrajectory;

NavState truthState(const AnalyticTrajectory& tr, Timestamp t, const Eigen::Vector3d& b_a,
                    const Eigen::Vector3d& b_w) {
  NavState x;
  x.t_ns = t;
  x.p = tr.p(toSec(t));
  x.q = tr.q(toSec(t));
  x.v = tr.v(toSec(t));
  x.b_a = b_a;
  x.b_w = b_w;
  return x;
}

double rotErr(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return logQuat(Eigen::Quaterniond(a.conjugate() * b)).norm();
}

// (3.174)-(3.181) on the analytic trajectory: second-order accurate.
TEST(ImuPropagator, TracksAnalyticTrajectory) {
  const AnalyticTrajectory tr;
  ImuOptions opt;
  const Eigen::Vector3d b_a(0.1, -0.05, 0.2), b_w(0.01, 0.02, -0.01);
  const auto samples = tr.samples(0.0, 1.0, 200.0, b_a, b_w);
  ImuPropagator prop(opt);
  ASSERT_TRUE(prop.addSample(samples[0]).ok());
  ASSERT_TRUE(prop.setState(truthState(tr, samples[0].t_ns, b_a, b_w)).ok());
  for (size_t k = 1; k < samples.size(); ++k) ASSERT_TRUE(prop.addSample(samples[k]).ok());
  const NavState truth = truthState(tr, samples.back().t_ns, b_a, b_w);
  EXPECT_EQ(prop.latest().t_ns, truth.t_ns);
  EXPECT_LT((prop.latest().p - truth.p).norm(), 2e-4);
  EXPECT_LT((prop.latest().v - truth.v).norm(), 2e-4);
  EXPECT_LT(rotErr(prop.latest().q, truth.q), 2e-5);
}

// A new optimization result for a past time re-propagates the buffered samples; the result equals
// propagating from that state from scratch, and an off-grid stamp uses an interpolated sample.
TEST(ImuPropagator, RepropagatesOnNewResult) {
  const AnalyticTrajectory tr;
  ImuOptions opt;
  opt.propagator_buffer_size = 500;
  const Eigen::Vector3d b_a(0.1, -0.05, 0.2), b_w(0.01, 0.02, -0.01);
  const auto samples = tr.samples(0.0, 1.0, 200.0, b_a, b_w);
  ImuPropagator prop(opt);
  for (const auto& s : samples) ASSERT_TRUE(prop.addSample(s).ok());
  EXPECT_FALSE(prop.hasState());
  // Result at t = 0.5 s exactly on a sample, with a slightly wrong bias.
  NavState x = truthState(tr, samples[100].t_ns, b_a + Eigen::Vector3d(0.01, 0, 0), b_w);
  ASSERT_TRUE(prop.setState(x).ok());
  NavState ref = x;
  for (size_t k = 101; k < samples.size(); ++k) ref = propagateMidpoint(ref, samples[k - 1], samples[k], opt);
  EXPECT_LT((prop.latest().p - ref.p).norm(), 1e-12);
  EXPECT_LT(rotErr(prop.latest().q, ref.q), 1e-12);
  EXPECT_EQ(prop.latest().b_a, x.b_a);
  // Off-grid result time: compare with the truth (interpolated boundary sample).
  const Timestamp t_off = samples[150].t_ns + 1'700'000;
  ASSERT_TRUE(prop.setState(truthState(tr, t_off, b_a, b_w)).ok());
  const NavState truth = truthState(tr, samples.back().t_ns, b_a, b_w);
  EXPECT_LT((prop.latest().p - truth.p).norm(), 5e-5);
  EXPECT_LT(rotErr(prop.latest().q, truth.q), 1e-5);
  // Buffer trimmed to the samples after the newest result, and bounded.
  EXPECT_LE(prop.bufferSize(), 52u);
  for (int k = 0; k < 1000; ++k) {
    ImuSample s = samples.back();
    s.t_ns += static_cast<Timestamp>(k + 1) * 5'000'000;
    ASSERT_TRUE(prop.addSample(s).ok());
  }
  EXPECT_EQ(prop.bufferSize(), 500u);
  ImuSample old = samples[0];
  EXPECT_FALSE(prop.addSample(old).ok());
}

// Virtual body-frame IMU (3.80)-(3.81): an IMU at an offset T_bi on the analytic body trajectory.
TEST(VirtualImu, RecoversBodyFrameMeasurements) {
  const AnalyticTrajectory tr;
  Pose T_bi(Eigen::Quaterniond(expQuat(Eigen::Vector3d(0.1, -0.3, 0.2))), Eigen::Vector3d(0.05, -0.03, 0.1));
  const Eigen::Matrix3d R_bi = T_bi.R();
  const double rate = 400.0;
  std::vector<ImuSample> imu;
  std::vector<ImuSample> body;
  for (int k = 0; k <= 200; ++k) {
    const double t = 0.2 + k / rate;
    // IMU-frame truth: p_wi = p_wb + R_wb p_bi, R_wi = R_wb R_bi; ω_i = R_bi^T ω_b.
    auto p_wi = [&](double tt) { return Eigen::Vector3d(tr.p(tt) + tr.R(tt) * T_bi.p); };
    const double h = 1e-4;
    const Eigen::Vector3d a_wi = (p_wi(t + h) - 2.0 * p_wi(t) + p_wi(t - h)) / (h * h);
    ImuSample si;
    si.t_ns = fromSec(t);
    si.acc = (tr.R(t) * R_bi).transpose() * (a_wi - tr.g);
    si.gyro = R_bi.transpose() * tr.omega(t);
    imu.push_back(si);
    ImuSample sb;
    sb.t_ns = si.t_ns;
    sb.acc = tr.specificForce(t);
    sb.gyro = tr.omega(t);
    body.push_back(sb);
  }
  const auto conv = VirtualImu::convert(imu, T_bi);
  ASSERT_EQ(conv.size(), imu.size());
  double worst_acc = 0.0, worst_gyro = 0.0;
  for (size_t k = 1; k + 1 < conv.size(); ++k) {
    EXPECT_EQ(conv[k].t_ns, body[k].t_ns);
    worst_acc = std::max(worst_acc, (conv[k].acc - body[k].acc).norm());
    worst_gyro = std::max(worst_gyro, (conv[k].gyro - body[k].gyro).norm());
  }
  // Gyro exact; accelerometer limited by the central difference of ω (O(Δt²)) and the numeric a_wi.
  EXPECT_LT(worst_gyro, 1e-12);
  EXPECT_LT(worst_acc, 2e-3);
  // Without the lever-arm terms the error is far larger: the test is sensitive to them.
  double no_lever = 0.0;
  for (size_t k = 1; k + 1 < conv.size(); ++k) {
    no_lever = std::max(no_lever, (R_bi * imu[k].acc - body[k].acc).norm());
  }
  EXPECT_GT(no_lever, 20.0 * worst_acc);
}

}  // namespace
}  // namespace msvio
