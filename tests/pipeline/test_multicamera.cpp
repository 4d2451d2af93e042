// Closed loop, thesis Ch. 5: the forward + downward rig with the real front-ends, master camera
// (forward) only against both cameras — synchronized (5.1.1, same-stamp frames) and asynchronous
// (5.1.2, 5.2: linear and quadratic trail interpolation). Each keeps tracking without a reset,
// optimizes trails of both cameras within one budget split evenly (5.3.3, features_per_camera),
// and stays within 1.5x of the ATE measured when the test was written (docs/multicamera.md). The
// sequential run is the pipelined one bit for bit; with one camera the multi-camera modes give the
// master-only run bit for bit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "msvio/eval/evaluate.h"
#include "msvio/io/euroc_reader.h"
#include "msvio/io/trajectory_io.h"
#include "msvio/pipeline/dataset_runner.h"
#include "msvio/sim/dataset.h"
#include "scoped_test_data.h"

namespace msvio {
namespace {

// Measured when the test was written (4-DOF keyframe ATE [m], seed 6, 20 s; docs/multicamera.md).
constexpr double kSyncMasterAte = 0.0132;
constexpr double kSyncBothAte = 0.0122;
constexpr double kAsyncMasterAte = 0.0132;
constexpr double kAsyncLinearAte = 0.0102;     // derotated (multicamera.derotate); plain 0.0099
constexpr double kAsyncQuadraticAte = 0.0111;  // derotated; plain 0.0112
constexpr double kAsyncPoseAte = 0.0116;  // App. F pose interpolation, Ceres solver
// multicamera.interpolation: imu on scenarios/async_square_stops.yaml (its seed 5, 20 s, longest).
constexpr double kSquareImuAte = 0.0047;        // cam0 master (derotated quadratic interpolation: 0.0046)
constexpr double kSquareImuCam1MasterAte = 0.0039;  // cam1 master (cam1 alone: 0.0047)
// multicamera.interpolation: imu on scenarios/async_square_low.yaml, seed 4 (the design).
constexpr double kLowSquareImuAte = 0.0041;      // the forward camera alone: 0.0111
constexpr double kHandOverAte = 0.0131;  // scenarios/sync_rig_blind_in_turn.yaml, 24 s

struct Flight {
  std::string dir;
  io::GroundTruth gt;
};

/// Renders the scenario (its first `cameras` cameras; 0: all; seed > 0 replaces its seed) into
/// test_data/NAME.
Flight render(const std::string& scenario_file, const std::string& name, size_t cameras = 0, int seed = 0) {
  Flight f;
  auto scenario = sim::loadScenario(scenario_file);
  EXPECT_TRUE(scenario.ok()) << scenario.status().message();
  if (!scenario.ok()) return f;
  if (cameras > 0) scenario->cameras.resize(cameras);
  if (seed > 0) scenario->opts.seed = seed;
  f.dir = std::string(MSVIO_BINARY_DIR) + "/test_data/" + name;
  std::filesystem::remove_all(f.dir);
  auto stats = sim::writeSimDataset(*scenario, f.dir);
  EXPECT_TRUE(stats.ok()) << stats.status().message();
  auto gt = io::readEurocGroundTruth(f.dir + "/mav0/state_groundtruth_estimate0/data.csv");
  EXPECT_TRUE(gt.ok()) << gt.status().message();
  if (gt.ok()) f.gt = std::move(*gt);
  return f;
}

EstimatorOptions rigOptions(MultiCameraMode mode, TrailInterpolation interpolation) {
  EstimatorOptions opt;  // as config/sim_rig_multicamera.yaml
  opt.imu.gravity_magnitude = 9.81;
  opt.window.selection.strategy = TrailSelectionStrategy::kEvenSplit;
  opt.window.marginalize_only_solved_trails = false;  // the preset's (measured better with two cameras)
  opt.multicamera.mode = mode;
  opt.multicamera.interpolation = interpolation;
  return opt;
}

struct Outcome {
  double ate_m = 0.0;
  size_t keyframes = 0;
  int resets = 0;
  int optimized = 0;
  int with_secondary = 0;  // optimizations with secondary-camera trails
  double mean_secondary = 0.0;
  Trajectory trajectory;
};

Outcome run(const Flight& f, const EstimatorOptions& opt, const char* label) {
  Outcome o;
  auto reader = openEuroc(f.dir + "/mav0");
  EXPECT_TRUE(reader.ok()) << reader.status().message();
  if (!reader.ok()) return o;
  auto r = runEstimatorOnDataset(*reader, opt);
  EXPECT_TRUE(r.ok()) << r.status().message();
  if (!r.ok()) return o;
  eval::EvalOptions eo;
  eo.alignment.method = "4dof";
  auto ev = eval::evaluateTrajectory(r->keyframes, f.gt, nullptr, eo);
  EXPECT_TRUE(ev.ok()) << ev.status().message();
  if (!ev.ok()) return o;
  o.ate_m = ev->ate.translation.rmse;
  o.keyframes = r->keyframes.size();
  o.resets = r->resets;
  int secondary = 0;
  for (const KeyframeTiming& t : r->timings) {
    if (t.features == 0) continue;
    ++o.optimized;
    EXPECT_LE(t.features, opt.window.max_features);
    EXPECT_EQ(t.features_per_camera.size(), reader->cameras().size());
    int sum = 0;
    for (const int n : t.features_per_camera) sum += n;
    EXPECT_EQ(sum, t.features);
    if (t.features_per_camera.size() > 1 && t.features_per_camera[1] > 0) {
      ++o.with_secondary;
      secondary += t.features_per_camera[1];
    }
  }
  o.mean_secondary = o.optimized > 0 ? static_cast<double>(secondary) / o.optimized : 0.0;
  o.trajectory = r->keyframes;
  std::printf(
      "%s: keyframes %zu, resets %d, ATE %.4f m, %d of %d optimizations with cam1 trails (mean %.1f)\n",
      label, o.keyframes, o.resets, o.ate_m, o.with_secondary, o.optimized, o.mean_secondary);
  return o;
}

TEST(MultiCamera, SynchronizedForwardDownRig) {
  const Flight f = render("scenarios/sync_rig_forward_down.yaml", "pipeline_multicamera_sync");
  const test::ScopedTestData cleanup(f.dir);
  ASSERT_FALSE(f.gt.poses.empty());
  const Outcome master =
      run(f, rigOptions(MultiCameraMode::kOff, TrailInterpolation::kLinear), "master only");
  const Outcome both =
      run(f, rigOptions(MultiCameraMode::kSynchronized, TrailInterpolation::kLinear), "synchronized, both");
  EXPECT_EQ(master.resets, 0);
  EXPECT_EQ(both.resets, 0);
  EXPECT_EQ(master.with_secondary, 0);
  EXPECT_GT(both.with_secondary, 0.9 * both.optimized);
  EXPECT_LT(master.ate_m, 1.5 * kSyncMasterAte);
  EXPECT_LT(both.ate_m, 1.5 * kSyncBothAte);
}

TEST(MultiCamera, AsynchronousForwardDownRig) {
  const Flight f = render("scenarios/async_rig_forward_down.yaml", "pipeline_multicamera_async");
  const test::ScopedTestData cleanup(f.dir);
  ASSERT_FALSE(f.gt.poses.empty());
  const Outcome master =
      run(f, rigOptions(MultiCameraMode::kOff, TrailInterpolation::kLinear), "master only");
  const Outcome linear =
      run(f, rigOptions(MultiCameraMode::kAsynchronous, TrailInterpolation::kLinear), "asynchronous, linear");
  const Outcome quadratic = run(f, rigOptions(MultiCameraMode::kAsynchronous, TrailInterpolation::kQuadratic),
                                "asynchronous, quadratic");
  // The assembly runs in stream order: the sequential run is the pipelined one bit for bit.
  EstimatorOptions sequential = rigOptions(MultiCameraMode::kAsynchronous, TrailInterpolation::kQuadratic);
  sequential.pipelined = false;
  const Outcome quadratic_seq = run(f, sequential, "asynchronous, quadratic, sequential");
  ASSERT_EQ(quadratic_seq.trajectory.size(), quadratic.trajectory.size());
  for (size_t i = 0; i < quadratic.trajectory.size(); ++i) {
    ASSERT_EQ(quadratic_seq.trajectory[i].t_ns, quadratic.trajectory[i].t_ns);
    ASSERT_EQ(quadratic_seq.trajectory[i].pose.p, quadratic.trajectory[i].pose.p) << "keyframe " << i;
    ASSERT_EQ(quadratic_seq.trajectory[i].pose.q.coeffs(), quadratic.trajectory[i].pose.q.coeffs());
  }
  for (const Outcome* o : {&master, &linear, &quadratic}) EXPECT_EQ(o->resets, 0);
  EXPECT_GT(linear.with_secondary, 0.9 * linear.optimized);
  EXPECT_GT(quadratic.with_secondary, 0.9 * quadratic.optimized);
  EXPECT_LT(master.ate_m, 1.5 * kAsyncMasterAte);
  EXPECT_LT(linear.ate_m, 1.5 * kAsyncLinearAte);
  EXPECT_LT(quadratic.ate_m, 1.5 * kAsyncQuadraticAte);
}

TEST(MultiCamera, PoseInterpolationOnTheAsynchronousRig) {
  // App. F: the secondary observations at their own time, the window's pose interpolated there
  // (Ceres solver). It tracks without a reset, uses the downward camera in the optimizations and
  // stays within 1.5x of the documented ATE (docs/multicamera.md, "Pose interpolation").
  const Flight f = render("scenarios/async_rig_forward_down.yaml", "pipeline_multicamera_async_pose");
  const test::ScopedTestData cleanup(f.dir);
  ASSERT_FALSE(f.gt.poses.empty());
  EstimatorOptions opt = rigOptions(MultiCameraMode::kAsynchronous, TrailInterpolation::kPose);
  opt.window.solver = WindowSolverType::kCeres;
  const Outcome pose = run(f, opt, "asynchronous, pose interpolation");
  EXPECT_EQ(pose.resets, 0);
  EXPECT_GT(pose.with_secondary, 0.9 * pose.optimized);
  EXPECT_LT(pose.ate_m, 1.5 * kAsyncPoseAte);
}

TEST(MultiCamera, ImuPropagationOnTheSquareWithStops) {
  // The secondary camera's frames at their own time, the keyframe state propagated there with the
  // IMU (multicamera.interpolation: imu, native solver), on the square with aggressive stops where
  // the image-plane interpolation errs most. With the downward camera as the master (the forward
  // view's observations propagated) both cameras beat the downward one alone.
  const Flight f = render("scenarios/async_square_stops.yaml", "pipeline_multicamera_square_imu");
  const test::ScopedTestData cleanup(f.dir);
  ASSERT_FALSE(f.gt.poses.empty());
  EstimatorOptions opt = rigOptions(MultiCameraMode::kAsynchronous, TrailInterpolation::kImu);
  opt.window.selection.strategy = TrailSelectionStrategy::kLongest;
  const Outcome imu = run(f, opt, "asynchronous, IMU propagation, cam0 master");
  EXPECT_EQ(imu.resets, 0);
  EXPECT_GT(imu.with_secondary, 0.9 * imu.optimized);
  EXPECT_LT(imu.ate_m, 1.5 * kSquareImuAte);
  opt.master_camera = 1;
  const Outcome imu1 = run(f, opt, "asynchronous, IMU propagation, cam1 master");
  EXPECT_EQ(imu1.resets, 0);
  EXPECT_LT(imu1.ate_m, 1.5 * kSquareImuCam1MasterAte);
  opt.multicamera.mode = MultiCameraMode::kOff;
  const Outcome cam1 = run(f, opt, "cam1 only");
  EXPECT_LT(imu1.ate_m, cam1.ate_m);
  // Refused with the extrinsics estimated online (the offset goes in front of a fixed extrinsic).
  opt.multicamera.mode = MultiCameraMode::kAsynchronous;
  opt.window.calibration.estimate_extrinsics = true;
  const Status refused = opt.validate();
  EXPECT_FALSE(refused.ok());
  EXPECT_NE(refused.message().find("interpolation: imu"), std::string::npos) << refused.message();
}

TEST(MultiCamera, BothCamerasBeatEitherAloneOnTheLowSquare) {
  // Thesis Table 5.2 on the design: the square flown 0.6 m over the floor past blank walls.
  // The downward camera alone initializes only late (its tracks do not last an initialization
  // window), the forward camera alone drifts; both, the downward frames propagated with the IMU,
  // track from the start and beat the forward camera (seed 4: 0.0041 against 0.0111 m).
  const Flight f = render("scenarios/async_square_low.yaml", "pipeline_multicamera_low_square", 0, 4);
  const test::ScopedTestData cleanup(f.dir);
  ASSERT_FALSE(f.gt.poses.empty());
  EstimatorOptions opt = rigOptions(MultiCameraMode::kOff, TrailInterpolation::kImu);
  opt.window.selection.strategy = TrailSelectionStrategy::kLongest;
  const Outcome forward = run(f, opt, "cam0 only");
  opt.master_camera = 1;
  auto reader = openEuroc(f.dir + "/mav0");
  ASSERT_TRUE(reader.ok()) << reader.status().message();
  auto down = runEstimatorOnDataset(*reader, opt);
  ASSERT_TRUE(down.ok()) << down.status().message();
  const double first_down_s =
      down->keyframes.empty() ? 1e9 : 1e-9 * static_cast<double>(down->keyframes.front().t_ns - f.gt.poses.front().t_ns);
  std::printf("cam1 only: %zu keyframes, the first %.1f s after the start\n", down->keyframes.size(), first_down_s);
  EXPECT_GT(first_down_s, 5.0) << "measured 7.9 s";
  opt.master_camera = 0;
  opt.multicamera.mode = MultiCameraMode::kAsynchronous;
  const Outcome both = run(f, opt, "asynchronous, IMU propagation");
  EXPECT_EQ(both.resets, 0);
  ASSERT_FALSE(both.trajectory.empty());
  ASSERT_FALSE(forward.trajectory.empty());
  EXPECT_LE(both.trajectory.front().t_ns, forward.trajectory.front().t_ns) << "tracks from the forward camera's start";
  EXPECT_LT(both.ate_m, 1.5 * kLowSquareImuAte);
  EXPECT_LT(both.ate_m, forward.ate_m);
}

TEST(MultiCamera, MasterHandOverWhileEachCameraIsBlind) {
  // Beyond the thesis (issue 13): the forward camera is covered from 6 to 11 s, the downward one
  // from 14 to 19 s (scenarios/sync_rig_blind_in_turn.yaml). Without hand-over the blind master
  // stops the keyframes and the visual outage resets the estimator; with it the downward camera
  // takes the keyframe clock over and hands it back, without a reset.
  const Flight f = render("scenarios/sync_rig_blind_in_turn.yaml", "pipeline_multicamera_blind");
  const test::ScopedTestData cleanup(f.dir);
  ASSERT_FALSE(f.gt.poses.empty());
  EstimatorOptions opt = rigOptions(MultiCameraMode::kSynchronized, TrailInterpolation::kLinear);
  opt.window.selection.strategy = TrailSelectionStrategy::kLongest;
  const Outcome without = run(f, opt, "synchronized, no hand-over");
  EXPECT_GE(without.resets, 1);
  opt.multicamera.handover = true;
  auto reader = openEuroc(f.dir + "/mav0");
  ASSERT_TRUE(reader.ok()) << reader.status().message();
  auto r = runEstimatorOnDataset(*reader, opt);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->resets, 0);
  std::vector<double> handovers;  // [s] event times
  for (const std::string& e : r->events) {
    if (e.find("keyframe clock handed") == std::string::npos) continue;
    handovers.push_back(std::atof(e.c_str()));
    std::printf("%s\n", e.c_str());
  }
  ASSERT_EQ(handovers.size(), 2u) << "to camera 1 when camera 0 goes blind, back when it sees again";
  eval::EvalOptions eo;
  eo.alignment.method = "4dof";
  auto ev = eval::evaluateTrajectory(r->keyframes, f.gt, nullptr, eo);
  ASSERT_TRUE(ev.ok()) << ev.status().message();
  for (const double t_h : handovers) {
    double worst = 0.0;
    for (size_t i = 0; i < ev->aligned.size(); ++i) {
      const double t = toSec(ev->aligned[i].t_ns);
      if (t < t_h - 0.1 || t > t_h + 0.5) continue;
      worst = std::max(worst, (ev->aligned[i].pose.p - ev->association.gt[i].pose.p).norm());
    }
    std::printf("hand-over at %.2f s: position error up to %.4f m in [-0.1, +0.5] s\n", t_h, worst);
    EXPECT_LT(worst, 0.02);  // the bound
  }
  std::printf("with hand-over: keyframes %zu, resets %d, ATE %.4f m\n", r->keyframes.size(), r->resets,
              ev->ate.translation.rmse);
  EXPECT_LT(ev->ate.translation.rmse, 1.5 * kHandOverAte);
  // Decided from the front-ends' results on the caller's thread: the sequential run is the same.
  EstimatorOptions seq = opt;
  seq.pipelined = false;
  auto reader2 = openEuroc(f.dir + "/mav0");
  ASSERT_TRUE(reader2.ok());
  auto r2 = runEstimatorOnDataset(*reader2, seq);
  ASSERT_TRUE(r2.ok());
  ASSERT_EQ(r2->keyframes.size(), r->keyframes.size());
  for (size_t i = 0; i < r->keyframes.size(); ++i) ASSERT_EQ(r2->keyframes[i].pose.p, r->keyframes[i].pose.p);
}

TEST(MultiCamera, OneCameraIsTheMasterOnlyRunBitForBit) {
  // The synchronized flight with its forward camera only: the multi-camera modes have no secondary
  // camera, and change nothing.
  const Flight f = render("scenarios/sync_rig_forward_down.yaml", "pipeline_multicamera_one", 1);
  const test::ScopedTestData cleanup(f.dir);
  ASSERT_FALSE(f.gt.poses.empty());
  Trajectory ref;
  for (const MultiCameraMode mode :
       {MultiCameraMode::kOff, MultiCameraMode::kSynchronized, MultiCameraMode::kAsynchronous}) {
    auto reader = openEuroc(f.dir + "/mav0");
    ASSERT_TRUE(reader.ok()) << reader.status().message();
    EstimatorOptions opt = rigOptions(mode, TrailInterpolation::kQuadratic);
    auto r = runEstimatorOnDataset(*reader, opt);
    ASSERT_TRUE(r.ok()) << r.status().message();
    if (mode == MultiCameraMode::kOff) {
      ref = r->keyframes;
      ASSERT_GT(ref.size(), 100u);
      continue;
    }
    ASSERT_EQ(r->keyframes.size(), ref.size()) << enumName(mode);
    for (size_t i = 0; i < ref.size(); ++i) {
      ASSERT_EQ(r->keyframes[i].t_ns, ref[i].t_ns);
      ASSERT_EQ(r->keyframes[i].pose.p, ref[i].pose.p) << enumName(mode) << " keyframe " << i;
      ASSERT_EQ(r->keyframes[i].pose.q.coeffs(), ref[i].pose.q.coeffs());
    }
  }
}

}  // namespace
}  // namespace msvio

namespace msvio {
namespace {

TEST(MultiCamera, OptionsRefuseTheOnlineTimeOffsetWithSecondaryCameras) {
  EstimatorOptions opt;
  opt.window.landmark_model = LandmarkModel::kAnchoredBearing;
  opt.window.calibration.estimate_time_offset = true;
  EXPECT_TRUE(validateOptions(opt).ok());
  opt.multicamera.mode = MultiCameraMode::kAsynchronous;
  const Status s = validateOptions(opt);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("estimate_time_offset"), std::string::npos) << s.message();
}

}  // namespace
}  // namespace msvio
