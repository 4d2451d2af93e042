// The depth-aided auxiliary velocity (thesis 7.5, docs/aux.md "Depth-aided velocity (7.5)") on a
// rendered flight without a rangefinder: scenarios/takeoff_uneven_floor_depth.yaml (takeoff,
// hover and a leg over two boxes, landing) with a depth stream registered to the downward camera,
// dataset.use_range false and estimator.aux.mode on. The depth frames reach the features of
// their camera's images, the state machine runs on the auxiliary altitude (takeoff, landing,
// rest), the auxiliary rows are accurate; then the same data with broken depth files (an
// undecodable one, one of the wrong size, an all-invalid one): clear input errors, no crash.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "msvio/eval/evaluate.h"
#include "msvio/io/config.h"
#include "msvio/io/euroc_reader.h"
#include "msvio/io/trajectory_io.h"
#include "msvio/io/tum_rgbd_reader.h"
#include "msvio/pipeline/app_config.h"
#include "msvio/pipeline/dataset_runner.h"
#include "msvio/sim/dataset.h"

namespace msvio {
namespace {

struct Flight {
  std::string dir;
  DatasetRunResult run;
  std::vector<OdometryOutput> rows;  // the final stream
  io::GroundTruth gt;
};

AppConfig config() {
  AppConfig cfg;
  Status s = loadOptionsFile("config/sim_rig.yaml", cfg);
  EXPECT_TRUE(s.ok()) << s.message();
  cfg.dataset.use_depth = true;   // the preset reads no depth
  cfg.dataset.use_range = false;  // the depth-aided velocity needs no rangefinder (7.5)
  cfg.estimator.odometry.aux.mode = AuxMode::kOn;
  return cfg;
}

Flight fly(const std::string& dir) {
  Flight out;
  out.dir = dir;
  const AppConfig cfg = config();
  auto reader = openDataset(dir, cfg.dataset);
  EXPECT_TRUE(reader.ok()) << reader.status().message();
  if (!reader.ok()) return out;
  DatasetRunSinks sinks;
  sinks.imu_rate = [&out](const OdometryOutput& o) { out.rows.push_back(o); };
  auto run = runEstimatorOnDataset(*reader, cfg.estimator, nullptr, 1.0, sinks);
  EXPECT_TRUE(run.ok()) << run.status().message();
  if (!run.ok()) return out;
  out.run = std::move(*run);
  for (const auto& e : out.run.events) std::printf("event %s\n", e.c_str());
  auto gt = io::readEurocGroundTruth(dir + "/mav0/state_groundtruth_estimate0/data.csv");
  EXPECT_TRUE(gt.ok()) << gt.status().message();
  out.gt = std::move(*gt);
  return out;
}

/// The rendered flight, in a folder of this test's own (ctest runs each test in its own process,
/// possibly at the same time).
std::string render() {
  auto scenario = sim::loadScenario("scenarios/takeoff_uneven_floor_depth.yaml");
  EXPECT_TRUE(scenario.ok()) << scenario.status().message();
  scenario->opts.landmarks.enabled = false;
  const std::string d = std::string(MSVIO_BINARY_DIR) + "/test_data/pipeline_aux_depth_" +
                        ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::filesystem::remove_all(d);
  auto stats = sim::writeSimDataset(*scenario, d);
  EXPECT_TRUE(stats.ok()) << stats.status().message();
  return d;
}

size_t gtIndex(const io::GroundTruth& gt, Timestamp t) {
  auto it = std::lower_bound(gt.poses.begin(), gt.poses.end(), t,
                             [](const StampedPose& p, Timestamp x) { return p.t_ns < x; });
  return std::min<size_t>(static_cast<size_t>(it - gt.poses.begin()), gt.poses.size() - 1);
}

void depthFramesReachTheFeaturesAndTheVelocity(const Flight& f) {
  ASSERT_TRUE(f.run.aux);
  ASSERT_TRUE(f.run.aux_stats);
  EXPECT_GT(f.run.depth_frames, 370);                      // 381: one per image, 19 s at 20 Hz
  EXPECT_EQ(f.run.depth_frames_used, f.run.depth_frames);  // same stamps as the images
  EXPECT_EQ(f.run.depth_frames_ignored, 0);
  EXPECT_EQ(f.run.depth_images_without_depth, 0);
  EXPECT_EQ(f.run.range_samples, 0);
  const AuxStats& a = *f.run.aux_stats;
  std::printf(
      "aux depth: %d frames, %d feature depths (%d no return, %d on edges); depth velocity used %d, too "
      "few %d, too few inliers %d, gated %d\n",
      f.run.depth_frames, f.run.depth_lookup.with_depth, f.run.depth_lookup.no_return,
      f.run.depth_lookup.edge, a.depth_accepted, a.depth_too_few, a.depth_too_few_inliers, a.depth_gated);
  // Measured: 52530 feature depths (138 per frame), 3795 without a return (below 5 cm on the
  // ground, holes), 3 on an edge (the sensor leaves no return at the box edges itself).
  EXPECT_GT(f.run.depth_lookup.with_depth, 100 * f.run.depth_frames);
  EXPECT_GT(a.depth_accepted, f.run.depth_frames * 9 / 10);
  EXPECT_EQ(a.flow_accepted, 0);
  EXPECT_EQ(a.range_accepted, 0);
}

void theStateMachineRunsOnTheAuxiliaryAltitude(const Flight& f) {
  ASSERT_FALSE(f.rows.empty());
  std::vector<OdometryState> states;
  for (const auto& o : f.rows) {
    ASSERT_TRUE(o.odometry_state);
    if (states.empty() || states.back() != *o.odometry_state) states.push_back(*o.odometry_state);
  }
  const std::vector<OdometryState> expected = {OdometryState::kRest, OdometryState::kNonIdeal,
                                               OdometryState::kNominal, OdometryState::kPreRest,
                                               OdometryState::kRest};
  EXPECT_EQ(states, expected);
  EXPECT_EQ(f.run.switch_stats.switches, 2);
  EXPECT_LT(f.run.switch_stats.max_position_step_m, 1e-9);
  // Takeoff detected on the altitude (rangeless_ground_range_m + the climb above the start):
  // the ground truth has climbed at least 13 cm then, and not much more.
  const auto takeoff = std::find_if(f.rows.begin(), f.rows.end(), [](const OdometryOutput& o) {
    return *o.odometry_state != OdometryState::kRest;
  });
  ASSERT_NE(takeoff, f.rows.end());
  const double z0 = f.gt.poses.front().pose.p.z();
  const double climbed = f.gt.poses[gtIndex(f.gt, takeoff->t_ns)].pose.p.z() - z0;
  std::printf("aux depth: takeoff detected at %.3f s, %.3f m above the start\n",
              toSec(takeoff->t_ns - f.rows.front().t_ns), climbed);
  // Measured 1.685 s, 0.133 m (0.25 m - 0.12 m of rangeless_ground_range_m).
  EXPECT_GT(climbed, 0.12);
  EXPECT_LT(climbed, 0.15);
}

void auxiliaryRowsAreAccurate(const Flight& f) {
  // While the auxiliary source is published in the air (non-ideal): body-frame velocity and the
  // height above the start against the ground truth.
  double v_err = 0.0, z_err = 0.0, v_ss = 0.0;
  int n = 0;
  const double z0_gt = f.gt.poses[gtIndex(f.gt, f.rows.front().t_ns)].pose.p.z();
  const double z0 = f.rows.front().state.p.z();
  for (const auto& o : f.rows) {
    if (*o.odometry_state != OdometryState::kNonIdeal) continue;
    const size_t g = gtIndex(f.gt, o.t_ns);
    ASSERT_EQ(f.gt.poses[g].t_ns, o.t_ns);
    const Eigen::Matrix3d R = o.state.q.toRotationMatrix(), Rg = f.gt.poses[g].pose.R();
    const double e = (R.transpose() * o.state.v - Rg.transpose() * f.gt.velocity[g]).norm();
    v_err = std::max(v_err, e);
    v_ss += e * e;
    z_err = std::max(z_err, std::abs((o.state.p.z() - z0) - (f.gt.poses[g].pose.p.z() - z0_gt)));
    ++n;
  }
  std::printf(
      "aux depth: %d non-ideal rows: velocity error up to %.4f m/s (RMS %.4f), height error up to %.4f m\n",
      n, v_err, std::sqrt(v_ss / std::max(n, 1)), z_err);
  // Measured on seed 3 (the scenario's): 243 rows, up to 0.0032 m/s (RMS 0.0021) and 2.7 mm; bounds ~1.5x.
  EXPECT_GT(n, 200);
  EXPECT_LT(v_err, 0.005);
  EXPECT_LT(z_err, 0.004);
}

TEST(AuxDepth, FlightWithoutARangefinder) {
  const std::string dir = render();
  const Flight f = fly(dir);
  ASSERT_TRUE(f.run.aux);
  {
    SCOPED_TRACE("depth frames");
    depthFramesReachTheFeaturesAndTheVelocity(f);
  }
  {
    SCOPED_TRACE("state machine");
    theStateMachineRunsOnTheAuxiliaryAltitude(f);
  }
  {
    SCOPED_TRACE("accuracy");
    auxiliaryRowsAreAccurate(f);
  }
  std::filesystem::remove_all(dir);
}

// The same flight with three broken depth files: an undecodable one, one of the wrong size and an
// all-invalid one (every pixel 0: no return). Each is reported, nothing crashes, the run goes on.
TEST(AuxDepth, BrokenDepthFilesAreReportedNotFatal) {
  const std::string dir = render();
  std::vector<std::filesystem::path> pngs;
  for (const auto& e : std::filesystem::directory_iterator(dir + "/mav0/depth0/data"))
    pngs.push_back(e.path());
  std::sort(pngs.begin(), pngs.end());
  ASSERT_GT(pngs.size(), 300u);
  { std::ofstream(pngs[100], std::ios::binary | std::ios::trunc) << "not a png"; }
  ASSERT_TRUE(cv::imwrite(pngs[150].string(), cv::Mat(24, 32, CV_16UC1, cv::Scalar(1000))));
  ASSERT_TRUE(cv::imwrite(pngs[200].string(), cv::Mat(480, 752, CV_16UC1, cv::Scalar(0))));
  const Flight f = fly(dir);
  ASSERT_TRUE(f.run.aux);
  int undecodable = 0, wrong_size = 0;
  for (const auto& e : f.run.events) {
    if (e.find("input: ") != 0) continue;
    if (e.find(pngs[100].filename().string()) != std::string::npos) ++undecodable;
    if (e.find(pngs[150].filename().string()) != std::string::npos && e.find("is 32x24") != std::string::npos)
      ++wrong_size;
  }
  EXPECT_EQ(undecodable, 1);
  EXPECT_EQ(wrong_size, 1);
  EXPECT_EQ(f.run.depth_frames_used, f.run.depth_frames - 2);
  EXPECT_EQ(f.run.depth_frames_ignored, 2);
  EXPECT_EQ(f.run.depth_images_without_depth, 2);
  // The all-invalid frame gives no depths, nor do the two without depth: the velocities of the
  // pairs that start at them are rejected.
  ASSERT_TRUE(f.run.aux_stats);
  EXPECT_GE(f.run.aux_stats->depth_too_few, 3);
  // Every IMU sample still has its row.
  EXPECT_GE(static_cast<int>(f.rows.size()), f.run.imu_samples - 2);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace msvio
