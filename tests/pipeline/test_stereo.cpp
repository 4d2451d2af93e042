// Synchronized stereo with left→right matching (thesis 5.1.1, issue 13; docs/multicamera.md,
// "Stereo matching"): the baseline makes the metric scale observable without motion.
//  - The real static EuRoC clip (../shared/data/euroc_v101_static, cam0 + cam1; cam1/data.csv lists
//    4 images that are missing: the reader skips them with a warning) through `msvio run --config
//    config/euroc_stereo.yaml`: the estimator initializes at rest from the stereo landmarks and the
//    position stays within 5 mm of the start; without the matching it waits for motion.
//  - The simulator's EuRoC-like room with its forward stereo pair (11 cm), a flight with a 10 s
//    hover: stereo ATE <= mono ATE, and the scale right after the hover within 1 %.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "msvio/eval/evaluate.h"
#include "msvio/io/euroc_reader.h"
#include "msvio/io/trajectory_io.h"
#include "msvio/pipeline/dataset_runner.h"
#include "msvio/sim/dataset.h"
#include "pipeline/cli_test_util.h"
#include "scoped_test_data.h"

namespace msvio {
namespace {

namespace fs = std::filesystem;

const char* const kStaticClip = "../shared/data/euroc_v101_static";

struct StaticRun {
  nlohmann::json summary;
  Trajectory keyframes, imu_rate;
  std::string log;
};

/// `msvio run` on the static clip with config/euroc_stereo.yaml (stereo: false: with the matching
/// switched off in a copy of it).
StaticRun runStatic(const std::string& name, bool stereo) {
  StaticRun r;
  const fs::path out = fs::path(MSVIO_BINARY_DIR) / "test_data" / ("stereo_static_" + name);
  fs::remove_all(out);
  fs::create_directories(out.parent_path());
  std::string config = "config/euroc_stereo.yaml";
  if (!stereo) {
    std::string text = test::slurp(config);
    const size_t at = text.find("stereo:\n      enabled: true");
    EXPECT_NE(at, std::string::npos) << "the preset turns the matching on";
    if (at != std::string::npos) text.replace(text.find("true", at), 4, "false");
    config = out.string() + ".yaml";
    std::ofstream(config) << text;
  }
  const test::Exec e = test::runMsvio(
      {"run", "--quiet", "--config", config, "--dataset", kStaticClip, "--out", out.string()}, out.string());
  r.log = e.out + e.err;
  // The preset's range-less rest mode publishes the held pose either way (exit status 0); without
  // the matching the primary waits for motion and estimates nothing (a warning says so).
  EXPECT_EQ(e.code, 0) << r.log;
  if (!stereo) {
    EXPECT_NE(r.log.find("the primary estimator estimated no state"), std::string::npos) << r.log;
    return r;
  }
  r.summary = test::expectValidRun(out, /*final_stream=*/true);
  auto kf = io::readTumTrajectory((out / "trajectory_keyframes.tum").string());
  auto imu = io::readTumTrajectory((out / "trajectory_imu.tum").string());
  EXPECT_TRUE(kf.ok() && imu.ok());
  if (kf.ok()) r.keyframes = std::move(*kf);
  if (imu.ok()) r.imu_rate = std::move(*imu);
  return r;
}

double maxDisplacement(const Trajectory& t) {
  double d = 0.0;
  for (const StampedPose& p : t) d = std::max(d, (p.pose.p - t.front().pose.p).norm());
  return d;
}

TEST(Stereo, StaticEurocClipInitializesAtRestAndStays) {
  ASSERT_TRUE(fs::is_directory(kStaticClip)) << kStaticClip;
  const StaticRun r = runStatic("on", true);
  // The 4 missing cam1 images are skipped, each with a warning.
  EXPECT_EQ(r.summary.value("reader_warnings", 0), 4) << r.log;
  EXPECT_NE(r.summary.value("events", nlohmann::json::array()).dump().find("initialized at rest"),
            std::string::npos)
      << r.summary.dump(1);
  EXPECT_EQ(r.summary.value("resets", -1), 0);
  ASSERT_GE(r.keyframes.size(), 30u) << "the clip is 4.85 s, at 10 keyframes/s after a 1 s window";
  // Initialized from the first window (10 keyframes, 0.1 s apart) after the first image.
  const double t_first_image = 1403715273.312143104;
  EXPECT_LT(toSec(r.keyframes.front().t_ns) - t_first_image, 1.5);
  const double kf_disp = maxDisplacement(r.keyframes), imu_disp = maxDisplacement(r.imu_rate);
  std::printf(
      "static clip, stereo: %zu keyframes from %.2f s, largest distance from the start %.4f m (keyframes), "
      "%.4f m (IMU rate)\n",
      r.keyframes.size(), toSec(r.keyframes.front().t_ns) - t_first_image, kf_disp, imu_disp);
  EXPECT_LT(kf_disp, 0.005);
  EXPECT_LT(imu_disp, 0.005);
  // Without the left-right matching the same preset waits for motion (no output at all).
  const StaticRun off = runStatic("off", false);
  EXPECT_EQ(off.log.find("initialized"), std::string::npos) << off.log;
}

// ---- The simulator's room flight with a hover ----------------------------------------------

struct Flight {
  std::string dir;
  io::GroundTruth gt;
};

constexpr double kHoverStart = 8.0, kHoverEnd = 18.0;  // [s] of the flight

Flight renderHoverFlight() {
  Flight f;
  auto scenario = sim::loadScenario("scenarios/euroc_room.yaml");  // forward stereo pair, 11 cm
  EXPECT_TRUE(scenario.ok()) << scenario.status().message();
  if (!scenario.ok()) return f;
  scenario->opts.duration_s = 24.0;
  auto& tr = scenario->opts.trajectory;
  tr.type = "waypoints";
  tr.yaw_mode = "fixed";
  // t, x, y, z, yaw, stop: 8 s of flight, a 10 s hover, 6 s of flight (OracleSim's hover flight).
  tr.waypoints = {0.0,  0.0, 0.0,  1.3, 0.0, 0.0,  2.0,  1.0,  0.6,  1.6, 0.4, 0.0, 4.0, 0.3,
                  1.2,  1.0, 0.8,  0.0, 6.0, -0.9, 0.3,  1.5,  0.2,  0.0, 8.0, 0.0, 0.0, 1.3,
                  0.0,  1.0, 18.0, 0.0, 0.0, 1.3,  0.0,  1.0,  20.0, 1.0, 0.6, 1.6, 0.4, 0.0,
                  22.0, 0.3, 1.2,  1.0, 0.8, 0.0,  24.0, -0.9, 0.3,  1.5, 0.2, 0.0};
  f.dir = std::string(MSVIO_BINARY_DIR) + "/test_data/pipeline_stereo_hover";
  fs::remove_all(f.dir);
  auto stats = sim::writeSimDataset(*scenario, f.dir);
  EXPECT_TRUE(stats.ok()) << stats.status().message();
  auto gt = io::readEurocGroundTruth(f.dir + "/mav0/state_groundtruth_estimate0/data.csv");
  EXPECT_TRUE(gt.ok()) << gt.status().message();
  if (gt.ok()) f.gt = std::move(*gt);
  return f;
}

EstimatorOptions roomOptions(MultiCameraMode mode, bool stereo) {
  EstimatorOptions opt;  // config/euroc_stereo.yaml's choices on the simulator's IMU
  opt.imu.gravity_magnitude = 9.81;
  opt.window.selection.strategy = TrailSelectionStrategy::kEvenSplit;
  opt.window.marginalize_only_solved_trails = mode == MultiCameraMode::kOff;
  opt.multicamera.mode = mode;
  opt.multicamera.stereo.enabled = stereo;
  return opt;
}

struct Outcome {
  double ate_m = 0.0;
  double scale_after_hover = 0.0;  ///< sim3 scale of the flight after the hover, aligned on its own
  double hover_drift_m = 0.0;      ///< keyframe position change over the hover (truth: at rest)
  int resets = -1;
};

Outcome run(const Flight& f, const EstimatorOptions& opt, const char* label) {
  Outcome o;
  auto reader = openEuroc(f.dir + "/mav0");
  EXPECT_TRUE(reader.ok()) << reader.status().message();
  if (!reader.ok()) return o;
  auto r = runEstimatorOnDataset(*reader, opt);
  EXPECT_TRUE(r.ok()) << r.status().message();
  if (!r.ok() || r->keyframes.empty()) return o;
  o.resets = r->resets;
  eval::EvalOptions eo;
  eo.alignment.method = "4dof";
  auto ev = eval::evaluateTrajectory(r->keyframes, f.gt, nullptr, eo);
  EXPECT_TRUE(ev.ok()) << ev.status().message();
  if (!ev.ok()) return o;
  o.ate_m = ev->ate.translation.rmse;
  const Timestamp t0 = f.gt.poses.front().t_ns;
  Trajectory after;
  const StampedPose* hover_begin = nullptr;
  const StampedPose* hover_end = nullptr;
  for (const StampedPose& p : r->keyframes) {
    const double t = toSec(p.t_ns - t0);
    if (t >= kHoverEnd) after.push_back(p);
    if (t >= kHoverStart + 0.5 && !hover_begin) hover_begin = &p;
    if (t <= kHoverEnd) hover_end = &p;
  }
  if (hover_begin && hover_end) o.hover_drift_m = (hover_end->pose.p - hover_begin->pose.p).norm();
  eo.alignment.method = "sim3";
  auto es = eval::evaluateTrajectory(after, f.gt, nullptr, eo);
  EXPECT_TRUE(es.ok()) << es.status().message();
  if (es.ok()) o.scale_after_hover = es->alignment.scale;
  std::printf("%s: keyframes %zu, resets %d, ATE %.4f m, drift over the hover %.4f m, scale after it %.4f\n",
              label, r->keyframes.size(), o.resets, o.ate_m, o.hover_drift_m, o.scale_after_hover);
  return o;
}

TEST(Stereo, SimulatedRoomFlightWithHover) {
  const Flight f = renderHoverFlight();
  const test::ScopedTestData cleanup(f.dir);
  ASSERT_FALSE(f.gt.poses.empty());
  const Outcome mono = run(f, roomOptions(MultiCameraMode::kOff, false), "mono (cam0)");
  const Outcome two = run(f, roomOptions(MultiCameraMode::kSynchronized, false), "two cameras, no matching");
  const Outcome stereo = run(f, roomOptions(MultiCameraMode::kSynchronized, true), "stereo matching");
  EXPECT_EQ(stereo.resets, 0);
  EXPECT_LE(stereo.ate_m, mono.ate_m);
  // Measured when the test was written (docs/multicamera.md): mono 0.0048, two cameras without the
  // matching 0.0040, stereo 0.0025 m; bound ~1.5x.
  EXPECT_LT(stereo.ate_m, 0.0038);
  EXPECT_NEAR(stereo.scale_after_hover, 1.0, 0.01);
  EXPECT_LE(stereo.ate_m, two.ate_m);
}

}  // namespace
}  // namespace msvio
