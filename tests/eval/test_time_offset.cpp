#include "msvio/eval/time_offset.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "msvio/core/so3.h"
#include "msvio/eval/evaluate.h"
#include "msvio/eval/synthetic.h"

namespace msvio::eval {
namespace {

/// The room flight sampled at `rate` with an arbitrary phase, stamped on a clock that runs
/// `offset` behind the ground truth (t_gt = t_est + offset), with optional rotation noise.
Trajectory shiftedEstimate(double duration, double rate, double phase, double offset, double rot_noise, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, rot_noise);
  Trajectory e;
  for (double t = 1.0 + phase; t < duration - 1.0; t += 1.0 / rate) {
    Pose p = roomFlightPose(t);
    if (rot_noise > 0) p.q = (p.q * expQuat(Eigen::Vector3d(n(rng), n(rng), n(rng)))).normalized();
    e.push_back({fromSec(t - offset), p});
  }
  return e;
}

TEST(TimeOffset, RecoversKnownOffsetAt200Hz) {
  const Trajectory gt = roomFlightTrajectory(40.0, 200.0, 0);
  TimeOffsetOptions o;
  o.mode = "estimate";
  for (double offset : {0.0237, -0.0413, 0.1234, 0.0, -0.3021}) {
    const Trajectory est = shiftedEstimate(40.0, 200.0, 0.0017, offset, 0.0, 1);
    Result<TimeOffsetEstimate> r = estimateTimeOffset(est, gt, o);
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_NEAR(r->offset, offset, 1e-3) << "offset " << offset;
    EXPECT_NEAR(r->offset, offset, 2e-4) << "offset " << offset;  // in practice far below 1 ms
    EXPECT_GT(r->correlation, 0.99);
  }
}

TEST(TimeOffset, RecoversOffsetFromNoisyLowerRateEstimate) {
  const Trajectory gt = roomFlightTrajectory(60.0, 200.0, 0);
  TimeOffsetOptions o;
  o.mode = "estimate";
  o.smoothing_sigma = 0.05;
  const Trajectory est = shiftedEstimate(60.0, 100.0, 0.0031, 0.0305, 5e-4, 2);
  Result<TimeOffsetEstimate> r = estimateTimeOffset(est, gt, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_NEAR(r->offset, 0.0305, 2e-3);
}

TEST(TimeOffset, EvaluateUsesEstimatedOffsetAndLinearSpeedFallback) {
  io::GroundTruth g;
  g.poses = roomFlightTrajectory(40.0, 200.0, 5 * kNsPerSec);
  Trajectory est = shiftedEstimate(40.0, 200.0, 0.0017, 0.0555, 0.0, 3);
  for (auto& s : est) s.t_ns += 5 * kNsPerSec;
  EvalOptions opt;
  opt.time_offset.mode = "estimate";
  opt.alignment.method = "se3";
  Result<EvaluationResult> r = evaluateTrajectory(est, g, nullptr, opt);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_TRUE(r->time_offset_estimate.has_value());
  EXPECT_NEAR(r->time_offset, 0.0555, 2e-4);
  // With the offset compensated, the residual error is interpolation error only.
  EXPECT_LT(r->ate.translation.rmse, 2e-3);
  // A given wrong offset leaves a visibly larger error (a test that can fail).
  opt.time_offset.mode = "given";
  opt.time_offset.offset = 0.0;
  Result<EvaluationResult> wrong = evaluateTrajectory(est, g, nullptr, opt);
  ASSERT_TRUE(wrong.ok());
  EXPECT_GT(wrong->ate.translation.rmse, 10 * r->ate.translation.rmse);
  // Position-only ground truth falls back to the linear speed.
  g.has_rotation = false;
  opt.time_offset.mode = "estimate";
  r = evaluateTrajectory(est, g, nullptr, opt);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->time_offset_estimate->signal, "linear_speed");
  EXPECT_NEAR(r->time_offset, 0.0555, 1e-3);
  EXPECT_FALSE(r->notes.empty());
}

TEST(TimeOffset, TooLittleDataIsAnError) {
  const Trajectory gt = roomFlightTrajectory(10.0, 200.0, 0);
  Trajectory tiny(gt.begin(), gt.begin() + 5);
  TimeOffsetOptions o;
  EXPECT_FALSE(estimateTimeOffset(tiny, gt, o).ok());
  // Disjoint clocks: no offset in +-0.5 s gives enough overlap.
  Trajectory far = gt;
  for (auto& s : far) s.t_ns += 100 * kNsPerSec;
  Result<TimeOffsetEstimate> r = estimateTimeOffset(far, gt, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("overlap"), std::string::npos);
}

TEST(TimeOffset, SpeedSignal) {
  Trajectory t;
  for (int i = 0; i < 11; ++i) {
    t.push_back({fromSec(0.1 * i), Pose(Eigen::Quaterniond(rotZ(0.05 * i)), Eigen::Vector3d(0.2 * i, 0, 0))});
  }
  std::vector<double> ts, v;
  speedSignal(t, true, &ts, &v);
  ASSERT_EQ(v.size(), 10u);
  EXPECT_NEAR(v[3], 0.5, 1e-12);  // 0.05 rad per 0.1 s
  EXPECT_NEAR(ts[0], 0.05, 1e-12);
  speedSignal(t, false, &ts, &v);
  EXPECT_NEAR(v[7], 2.0, 1e-12);
}

}  // namespace
}  // namespace msvio::eval
