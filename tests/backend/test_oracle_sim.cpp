// The back-end on simulator output with an oracle front-end: the simulator's ground-truth
// landmark observations (observations.csv) plus 1 px Gaussian pixel noise, its IMU stream
// (mav0/imu0, ADIS16448-grade noise and bias random walk) and its calibration, the window started
// from perturbed ground truth. Proves the estimator before the real front-end is connected.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "backend/oracle_sim_input.h"
#include "backend/oracle_window.h"
#include "msvio/io/euroc_reader.h"
#include "msvio/sensors/camera.h"
#include "msvio/sim/dataset.h"

namespace msvio {
namespace {

using test::simulateOracleInput;

/// Metric scale of the window after keyframe k: estimated over true distance between its oldest
/// and newest keyframe positions (0 when the window spans less than 5 cm, i.e. no baseline at all;
/// -1 when the oldest keyframe is not in the input).
double windowScale(const test::OracleInput& in, const SlidingWindow& w, size_t k) {
  const NavState first = w.state(0), last = w.latest();
  const auto it = std::find_if(in.keyframes.begin(), in.keyframes.end(),
                               [&](const test::OracleKeyframe& f) { return f.truth.t_ns == first.t_ns; });
  if (it == in.keyframes.end()) return -1.0;
  const double d_gt = (in.keyframes[k].truth.p - it->truth.p).norm();
  return d_gt > 0.05 ? (last.p - first.p).norm() / d_gt : 0.0;
}

// Issue acceptance: EuRoC-like room flight, 1 px noise, ~150 features, 5 seeds: ATE (4-DOF)
// ≤ 0.05 m and ≤ 1°, no divergence, NEES of position + yaw and of velocity within [0.5, 2] × dim
// (docs/backend.md, "Consistency").
class OracleSimSeeds : public ::testing::TestWithParam<int> {};

TEST_P(OracleSimSeeds, RoomFlightIsAccurate) {
  const int seed = GetParam();
  SlidingWindowOptions wo;
  wo.max_features = 150;
  // The gauge: the thesis' (default; the table of docs/backend.md "Consistency"). With it on the
  // initial window's newest keyframe (MSVIO_TEST_GAUGE=newest) the 1 cm σ of the gauge prior is
  // as large as this 20 s flight's errors and the position + yaw NEES drops below 2 / 4 on
  // seeds 3-5 (with MSVIO_TEST_GAUGE_SIGMA_P=0.001: 2.9-7.4 / 4; docs/backend.md).
  if (const char* it = std::getenv("MSVIO_TEST_ITERS")) wo.max_iterations = std::atoi(it);  // experiments
  if (std::getenv("MSVIO_TEST_REUSE")) wo.reuse_marginalized_observations = true;
  if (std::getenv("MSVIO_TEST_FEJ")) wo.first_estimate_jacobians = true;
  if (const char* g = std::getenv("MSVIO_TEST_GAUGE")) {  // comparison: oldest / newest
    ASSERT_TRUE(parseEnum(std::string(g), wo.gauge.keyframe)) << g;
  }
  if (const char* g = std::getenv("MSVIO_TEST_GAUGE_SIGMA_P")) wo.gauge.sigma_position = std::atof(g);  // experiments
  if (const char* px = std::getenv("MSVIO_TEST_ASSUMED_PX")) wo.pixel_noise_px = std::atof(px);  // diagnosis only
  if (const char* m = std::getenv("MSVIO_TEST_LANDMARK_MODEL")) {  // comparison
    ASSERT_TRUE(parseEnum(std::string(m), wo.landmark_model)) << m;
  }
  const test::OracleInput in =
      simulateOracleInput("scenarios/euroc_room.yaml", seed, 20.0,
                          std::getenv("MSVIO_TEST_PX") ? std::atof(std::getenv("MSVIO_TEST_PX")) : 1.0,
                          "oracle_room_" + std::to_string(seed));
  ASSERT_GT(in.keyframes.size(), 150u);
  const test::OracleRun r = test::runOracleWindow(in, wo, seed);
  std::printf("seed %d: %d keyframes (%d oldest marg.), ATE %.4f m (max %.4f), rot %.3f deg | NEES pos %.2f/3, "
              "pos+yaw %.2f/4, tilt %.2f/2, vel %.2f/3\n",
              seed, r.keyframes, r.oldest_marginalizations, r.ate_rmse_m, r.max_err_m, r.rot_rmse_deg, r.nees_pos,
              r.nees_pos_yaw, r.nees_tilt, r.nees_vel);
  EXPECT_EQ(r.failed_steps, 0);
  EXPECT_LT(r.ate_rmse_m, 0.05);
  EXPECT_LT(r.rot_rmse_deg, 1.0);
  EXPECT_LT(r.max_err_m, 0.25);  // no divergence
  // Consistency (issue acceptance): average NEES within [0.5, 2] × its dimension, for the
  // published position + yaw (4-DOF) and velocity (3-DOF) covariances. Holds with the
  // anchored-bearing landmarks (default); the thesis' inverse-depth model over-claims 1.5-10×.
  if (wo.landmark_model == LandmarkModel::kAnchoredBearing && !std::getenv("MSVIO_TEST_ASSUMED_PX") && !std::getenv("MSVIO_TEST_PX")) {
    EXPECT_GT(r.nees_pos_yaw, 0.5 * 4);
    EXPECT_LT(r.nees_pos_yaw, 2.0 * 4);
    EXPECT_GT(r.nees_vel, 0.5 * 3);
    EXPECT_LT(r.nees_vel, 2.0 * 3);
  }
}

INSTANTIATE_TEST_SUITE_P(Seeds, OracleSimSeeds, ::testing::Values(1, 2, 3, 4, 5));

// marginalize_only_solved_trails (issue 10): seed 1 measured 0.0202 m, pos+yaw NEES 5.55/4 with
// it (0.0225 m, 6.62/4 without).
TEST(OracleSim, OnlySolvedTrailsEnterThePrior) {
  SlidingWindowOptions wo;
  wo.max_features = 150;
  wo.marginalize_only_solved_trails = true;
  const test::OracleInput in = simulateOracleInput("scenarios/euroc_room.yaml", 1, 20.0, 1.0, "oracle_room_solved_1");
  const test::OracleRun r = test::runOracleWindow(in, wo, 1);
  std::printf("only solved trails, seed 1: ATE %.4f m, NEES pos+yaw %.2f/4, vel %.2f/3\n", r.ate_rmse_m,
              r.nees_pos_yaw, r.nees_vel);
  EXPECT_EQ(r.failed_steps, 0);
  EXPECT_LT(r.ate_rmse_m, 1.5 * 0.0202);
  EXPECT_GT(r.nees_pos_yaw, 0.5 * 4);
  EXPECT_LT(r.nees_pos_yaw, 2.0 * 4);
  EXPECT_LT(r.nees_vel, 2.0 * 3);
}

// Two-way marginalization during hover (3.6.3): 8 s of excited flight through waypoints, then
// 12 s at rest. While hovering, the two newest keyframes have no parallax, so the second newest is
// dropped and the window keeps excited keyframes from the flight; the window's metric scale (the
// baseline between the window's oldest and newest keyframes, estimated vs true) must not drift. One-way marginalization (always
// the oldest) is run on the same data for comparison.
TEST(OracleSim, HoverKeepsExcitedKeyframesAndScale) {
  const test::OracleInput in = simulateOracleInput(
      "scenarios/euroc_room.yaml", 3, 20.0, 1.0, "oracle_hover",
      [](sim::Scenario& s) {
        s.opts.trajectory.type = "waypoints";
        s.opts.trajectory.yaw_mode = "fixed";
        // t, x, y, z, yaw, stop
        s.opts.trajectory.waypoints = {0.0, 0.0, 0.0,  1.3, 0.0, 0.0,  2.0, 1.0, 0.6,  1.6, 0.4, 0.0,
                                       4.0, 0.3, 1.2,  1.0, 0.8, 0.0,  6.0, -0.9, 0.3, 1.5, 0.2, 0.0,
                                       8.0, 0.0, 0.0,  1.3, 0.0, 1.0,  20.0, 0.0, 0.0, 1.3, 0.0, 1.0};
      });
  ASSERT_GT(in.keyframes.size(), 150u);
  const Timestamp t0 = in.keyframes.front().truth.t_ns;
  for (const bool two_way : {true, false}) {
    SlidingWindowOptions wo;
    if (!two_way) wo.keyframe_parallax_px = 0.0;
    double scale_hover_start = 0.0, scale_end = 0.0, oldest_kf_s_end = 0.0;
    auto scaleOf = [&](const SlidingWindow& w, size_t k) { return windowScale(in, w, k); };
    const test::OracleRun r = test::runOracleWindow(in, wo, 3, {}, 20, [&](const SlidingWindow& w, size_t k) {
      const double t = toSec(in.keyframes[k].truth.t_ns - t0);
      if (std::abs(t - 9.0) < 0.05) scale_hover_start = scaleOf(w, k);
      if (k + 1 == in.keyframes.size()) {
        scale_end = scaleOf(w, k);
        oldest_kf_s_end = toSec(w.state(0).t_ns - t0);
      }
    });
    std::printf("%s: ATE %.4f m, rot %.3f deg, window scale at hover start %.4f, after 11 s of hover %.4f, "
                "oldest window keyframe at the end: t = %.1f s, %d oldest marginalizations\n",
                two_way ? "two-way" : "one-way", r.ate_rmse_m, r.rot_rmse_deg, scale_hover_start, scale_end,
                oldest_kf_s_end, r.oldest_marginalizations);
    EXPECT_EQ(r.failed_steps, 0);
    if (two_way) {
      EXPECT_LT(oldest_kf_s_end, 8.5);  // the excited flight keyframes are still in the window
      EXPECT_NEAR(scale_hover_start, 1.0, 0.02);
      EXPECT_NEAR(scale_end, scale_hover_start, 0.01);
      EXPECT_LT(r.ate_rmse_m, 0.05);
    }
  }
}

// A minute of hover with yaw turns (3.6.3 with the rotation removed from the parallax): 8 s of
// excited flight, then 60 s at rest turning ±1 rad in place several times and resting up to 12 s.
// A turn in place has pixel parallax but no translation, so the second newest keyframe keeps being
// dropped and the excited keyframes stay in the window (metric scale observable); the merged IMU
// span is capped at max_imu_factor_dt_s by keeping a keyframe, so no IMU factor is ever left out;
// the published covariance stays consistent throughout.
TEST(OracleSim, LongHoverWithYawTurnsKeepsScaleImuFactorsAndCovariance) {
  const test::OracleInput in = simulateOracleInput(
      "scenarios/euroc_room.yaml", 4, 68.0, 1.0, "oracle_hover_yaw", [](sim::Scenario& s) {
        s.opts.trajectory.type = "waypoints";
        s.opts.trajectory.yaw_mode = "fixed";
        // t, x, y, z, yaw, stop: the flight of HoverKeepsExcitedKeyframesAndScale, then turns.
        s.opts.trajectory.waypoints = {
            0.0,  0.0,  0.0, 1.3, 0.0, 0.0,  2.0,  1.0, 0.6, 1.6, 0.4, 0.0,  4.0,  0.3, 1.2, 1.0, 0.8, 0.0,
            6.0,  -0.9, 0.3, 1.5, 0.2, 0.0,  8.0,  0.0, 0.0, 1.3, 1.0, 1.0,  11.0, 0.0, 0.0, 1.3, 2.0, 1.0,
            17.0, 0.0,  0.0, 1.3, 2.0, 1.0,  20.0, 0.0, 0.0, 1.3, 0.0, 1.0,  26.0, 0.0, 0.0, 1.3, 0.0, 1.0,
            29.0, 0.0,  0.0, 1.3, 1.0, 1.0,  35.0, 0.0, 0.0, 1.3, 1.0, 1.0,  38.0, 0.0, 0.0, 1.3, 2.0, 1.0,
            44.0, 0.0,  0.0, 1.3, 2.0, 1.0,  47.0, 0.0, 0.0, 1.3, 0.0, 1.0,  56.0, 0.0, 0.0, 1.3, 1.0, 1.0,
            68.0, 0.0,  0.0, 1.3, 1.0, 1.0};
      });
  ASSERT_GT(in.keyframes.size(), 600u);
  const Timestamp t0 = in.keyframes.front().truth.t_ns;
  SlidingWindowOptions wo;
  // Translation-only parallax: with the raw criterion every yaw turn marginalizes the excited
  // flight keyframes and the window loses its metric baseline.
  wo.parallax_without_rotation = true;
  double scale_hover_start = 0.0, scale_end = 0.0, worst_scale_err = 0.0, oldest_kf_s_end = 0.0;
  double max_hover_err = 0.0;
  auto scaleOf = [&](const SlidingWindow& w, size_t k) { return windowScale(in, w, k); };
  const test::OracleRun r = test::runOracleWindow(in, wo, 4, {}, 20, [&](const SlidingWindow& w, size_t k) {
    const double t = toSec(in.keyframes[k].truth.t_ns - t0);
    if (t < 9.0) return;
    const double scale = scaleOf(w, k);
    if (std::abs(t - 9.0) < 0.05) scale_hover_start = scale;
    worst_scale_err = std::max(worst_scale_err, std::abs(scale - 1.0));
    max_hover_err = std::max(max_hover_err, (w.latest().p - in.keyframes[k].truth.p).norm());
    if (k + 1 == in.keyframes.size()) {
      scale_end = scale;
      oldest_kf_s_end = toSec(w.state(0).t_ns - t0);
    }
  });
  std::printf("hover with yaw turns: ATE %.4f m, rot %.3f deg, max error in hover %.4f m, window scale at hover "
              "start %.4f, at the end %.4f (worst |s - 1| %.4f), oldest window keyframe at the end t = %.1f s, "
              "%d oldest marginalizations, %d IMU factors left out, %d keyframes without covariance | NEES "
              "pos+yaw %.2f/4, vel %.2f/3\n",
              r.ate_rmse_m, r.rot_rmse_deg, max_hover_err, scale_hover_start, scale_end, worst_scale_err,
              oldest_kf_s_end, r.oldest_marginalizations, r.long_imu_skipped, r.covariance_failures, r.nees_pos_yaw,
              r.nees_vel);
  EXPECT_EQ(r.failed_steps, 0);
  EXPECT_EQ(r.long_imu_skipped, 0);
  EXPECT_EQ(r.covariance_failures, 0);
  EXPECT_LT(oldest_kf_s_end, 8.5);  // excited flight keyframes are still in the window
  EXPECT_NEAR(scale_hover_start, 1.0, 0.02);
  EXPECT_LT(worst_scale_err, 0.04);
  EXPECT_LT(r.ate_rmse_m, 0.015);
  EXPECT_LT(max_hover_err, 0.05);
  EXPECT_GT(r.nees_pos_yaw, 0.5 * 4);
  EXPECT_LT(r.nees_pos_yaw, 2.0 * 4);
  EXPECT_GT(r.nees_vel, 0.5 * 3);
  EXPECT_LT(r.nees_vel, 2.0 * 3);
}

}  // namespace
}  // namespace msvio
