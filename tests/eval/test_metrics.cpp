#include "msvio/eval/metrics.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "msvio/core/so3.h"
#include "msvio/eval/evaluate.h"
#include "msvio/eval/statistics.h"

namespace msvio::eval {
namespace {

constexpr double kDeg = 180.0 / M_PI;

StampedPose sp(double t, const Eigen::Vector3d& p, double yaw = 0.0) {
  return {fromSec(t), Pose(Eigen::Quaterniond(rotZ(yaw)), p)};
}

/// Five poses along x, worked out by hand (docs/eval.md, "hand-checked example").
struct HandExample {
  Trajectory gt = {sp(0, {0, 0, 0}), sp(1, {1, 0, 0}), sp(2, {2, 0, 0}), sp(3, {3, 0, 0}), sp(4, {4, 0, 0})};
  Trajectory est = {sp(0, {0, 0, 0}), sp(1, {1, 0.1, 0}), sp(2, {2, 0, 0.2}, 0.1), sp(3, {3, -0.1, 0}),
                    sp(4, {4.3, 0, 0})};
};

TEST(Metrics, AteOnHandExample) {
  HandExample h;
  const AteResult a = computeAte(h.est, h.gt, true);
  // Position errors 0, 0.1, 0.2, 0.1, 0.3 [m].
  EXPECT_NEAR(a.translation.rmse, std::sqrt(0.15 / 5), 1e-12);
  EXPECT_NEAR(a.translation.mean, 0.14, 1e-12);
  EXPECT_NEAR(a.translation.median, 0.1, 1e-12);
  EXPECT_NEAR(a.translation.max, 0.3, 1e-12);
  EXPECT_NEAR(a.translation.min, 0.0, 1e-12);
  EXPECT_NEAR(a.translation.std, std::sqrt(0.052 / 5), 1e-12);
  EXPECT_NEAR(a.translation.q1, 0.1, 1e-12);
  EXPECT_NEAR(a.translation.q3, 0.2, 1e-12);
  // Rotation errors 0, 0, 0.1 rad, 0, 0.
  EXPECT_NEAR(a.rotation.rmse, 0.1 * kDeg / std::sqrt(5.0), 1e-9);
  EXPECT_NEAR(a.rotation.max, 0.1 * kDeg, 1e-9);
  EXPECT_NEAR(a.rotation.median, 0.0, 1e-12);
  const DriftResult d = computeDrift(h.est, h.gt);
  EXPECT_NEAR(d.final_drift, 0.3, 1e-12);
  EXPECT_NEAR(d.gt_path_length, 4.0, 1e-12);
  EXPECT_NEAR(d.drift_percent, 7.5, 1e-10);
  const double est_len = std::hypot(1.0, 0.1) + std::sqrt(1 + 0.01 + 0.04) + std::sqrt(1 + 0.01 + 0.04) +
                         std::hypot(1.3, 0.1);
  EXPECT_NEAR(d.est_path_length, est_len, 1e-12);
}

TEST(Metrics, RpeOnHandExample) {
  HandExample h;
  RpeOptions o;
  o.lengths = {2.0};
  Result<std::vector<RpeSegment>> r = computeRpe(h.est, h.gt, true, o);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->size(), 1u);
  const RpeSegment& s = r->front();
  // Pairs (0,2), (1,3), (2,4). E(0,2) = (Rz(0.1), [0, 0, 0.2]); E(1,3) = (I, [0, -0.2, 0]);
  // E(2,4) = (Rz(-0.1), Rz(-0.1) [2.3, 0, -0.2] - [2, 0, 0]).
  ASSERT_EQ(s.pairs, 3u);
  const double e3 = std::sqrt(std::pow(2.3 * std::cos(0.1) - 2.0, 2) + std::pow(2.3 * std::sin(0.1), 2) + 0.04);
  EXPECT_NEAR(s.translation.max, e3, 1e-12);
  EXPECT_NEAR(s.translation.mean, (0.2 + 0.2 + e3) / 3, 1e-12);
  EXPECT_NEAR(s.translation.rmse, std::sqrt((0.04 + 0.04 + e3 * e3) / 3), 1e-12);
  EXPECT_NEAR(s.translation.median, 0.2, 1e-12);
  EXPECT_NEAR(s.translation_percent.mean, 100 * (0.4 + e3) / 3 / 2.0, 1e-10);
  EXPECT_NEAR(s.rotation.mean, 0.2 / 3 * kDeg, 1e-9);
  EXPECT_NEAR(s.rotation.max, 0.1 * kDeg, 1e-9);
  EXPECT_NEAR(s.rotation_per_m.mean, 0.2 / 3 * kDeg / 2.0, 1e-9);
  // Fractions of the 4 m path: 0.5 → 2 m, same pairs; 1.0 → 4 m, one pair (0,4) with error 0.3.
  o.lengths.clear();
  o.length_fractions = {0.5, 1.0};
  r = computeRpe(h.est, h.gt, true, o);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ((*r)[0].pairs, 3u);
  EXPECT_NEAR((*r)[0].length, 2.0, 1e-12);
  EXPECT_EQ((*r)[1].pairs, 1u);
  EXPECT_NEAR((*r)[1].translation.max, 0.3, 1e-12);
  // Stride 2 starts at 0 and 2 only.
  o.length_fractions = {0.5};
  o.stride = 2;
  r = computeRpe(h.est, h.gt, true, o);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ((*r)[0].pairs, 2u);
  // Position-only ground truth: world-frame displacement error; pair (2,4): |[0.3,0,-0.2]|.
  o.stride = 1;
  r = computeRpe(h.est, h.gt, false, o);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR((*r)[0].translation.max, std::sqrt(0.09 + 0.04), 1e-12);
  EXPECT_EQ((*r)[0].rotation.count, 0u);
}

TEST(Metrics, ThroughEvaluateWithoutAlignment) {
  HandExample h;
  io::GroundTruth g;
  g.poses = h.gt;
  EvalOptions o;
  o.alignment.method = "none";
  o.rpe.lengths = {2.0};
  Result<EvaluationResult> r = evaluateTrajectory(h.est, g, nullptr, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_NEAR(r->ate.translation.rmse, std::sqrt(0.03), 1e-12);
  EXPECT_NEAR(r->drift.final_drift, 0.3, 1e-12);
  EXPECT_EQ(r->rpe.front().pairs, 3u);
  EXPECT_NEAR(r->series.euler_error[2](2), 0.1 * kDeg, 1e-9);
  EXPECT_NEAR(r->series.position_error[4](0), 0.3, 1e-12);
}

TEST(Statistics, StatsAndChiSquare) {
  const ErrorStats s = computeStats({4, 1, 3, 2});
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.q1, 1.75);
  EXPECT_DOUBLE_EQ(s.q3, 3.25);
  EXPECT_NEAR(s.rmse, std::sqrt(30.0 / 4), 1e-15);
  EXPECT_EQ(computeStats({}).count, 0u);
  // Reference quantiles (standard tables).
  EXPECT_NEAR(chiSquareQuantile(0.95, 1), 3.841458820694124, 1e-9);
  EXPECT_NEAR(chiSquareQuantile(0.95, 3), 7.814727903251178, 1e-9);
  EXPECT_NEAR(chiSquareQuantile(0.95, 6), 12.591587243743977, 1e-9);
  EXPECT_NEAR(chiSquareQuantile(0.025, 3000), 2850.1, 0.1);  // Wilson-Hilferty: 2850.11
  EXPECT_NEAR(chiSquareCdf(3.0, 3), 0.6083748237289110, 1e-12);
}

// Independent draws keep their count; an AR(1) series x_k = φ x_{k-1} + w_k has
// N_eff = N (1 − φ) / (1 + φ) (its autocorrelation is φ^k); the squared values of a random walk
// (what a drifting VIO error gives its NEES) have far fewer independent samples than poses.
TEST(Statistics, EffectiveSampleSizeOfCorrelatedSeries) {
  std::mt19937_64 rng(9);
  std::normal_distribution<double> n(0.0, 1.0);
  const std::size_t N = 20000;
  std::vector<double> iid(N), ar(N), walk_sq(N);
  double a = 0.0, w = 0.0;
  for (std::size_t k = 0; k < N; ++k) {
    iid[k] = n(rng);
    a = 0.9 * a + n(rng);
    ar[k] = a;
    w += n(rng);
    walk_sq[k] = w * w;
  }
  EXPECT_NEAR(effectiveSampleSize(iid) / N, 1.0, 0.1);
  EXPECT_NEAR(effectiveSampleSize(ar) / (N * 0.1 / 1.9), 1.0, 0.2);
  EXPECT_LT(effectiveSampleSize(walk_sq), 0.01 * N);
  EXPECT_GE(effectiveSampleSize(walk_sq), 1.0);
  EXPECT_EQ(effectiveSampleSize({1.0, 2.0}), 2.0);
  EXPECT_EQ(effectiveSampleSize(std::vector<double>(10, 3.0)), 10.0);
  // A long, strongly correlated series (an hour of 200 Hz poses would be 720000).
  std::vector<double> ar_long(200000);
  a = 0.0;
  for (double& v : ar_long) v = a = 0.99 * a + n(rng);
  EXPECT_NEAR(effectiveSampleSize(ar_long) / (200000 * 0.01 / 1.99), 1.0, 0.2);
}

}  // namespace
}  // namespace msvio::eval
