// End-to-end estimator tests on real data.
#include <algorithm>

#include <gtest/gtest.h>

#include "msvio/io/euroc_reader.h"
#include "msvio/io/rig_io.h"
#include "msvio/pipeline/estimator.h"

namespace msvio {
namespace {

// The static EuRoC excerpt: the vehicle sits on the ground. The estimator must notice that it is
// at rest, keep waiting for motion instead of initializing, and never reset or publish a state.
TEST(Estimator, StaticEurocWaitsForMotion) {
  DatasetOptions dopt;
  dopt.cameras = {"cam0"};
  auto reader = openEuroc("../shared/data/euroc_v101_static/mav0", dopt);
  ASSERT_TRUE(reader.ok()) << reader.status().message();
  EstimatorOptions opt;
  auto est = Estimator::create(opt, rigFromDataset(*reader));
  ASSERT_TRUE(est.ok()) << est.status().message();
  int keyframe_outputs = 0;
  std::vector<std::string> events;
  (*est)->setKeyframeCallback([&](const OdometryOutput&) { ++keyframe_outputs; });
  (*est)->setEventCallback([&](Timestamp, const std::string& e) { events.push_back(e); });
  LoadedMeasurement m;
  int images = 0, errors = 0;
  while (reader->nextLoaded(m)) {
    if (const auto* imu = std::get_if<ImuSample>(&m)) {
      errors += (*est)->addImu(*imu).ok() ? 0 : 1;
    } else if (const auto* img = std::get_if<ImageFrame>(&m)) {
      ++images;
      errors += (*est)->addImage(*img).ok() ? 0 : 1;
    }
  }
  (*est)->flush();  // pipelined (default): the back-end may still be one or two images behind
  EXPECT_EQ(images, 95);  // cam0 only
  EXPECT_LE(errors, 1);  // the very first image may precede the first IMU sample
  EXPECT_EQ((*est)->status(), EstimatorStatus::kWaitingForMotion);
  EXPECT_EQ(keyframe_outputs, 0);
  EXPECT_EQ((*est)->resets(), 0);
  EXPECT_GT((*est)->initializationAttempts(), 5);
  ASSERT_FALSE(events.empty());
  EXPECT_NE(events.front().find("waiting for motion"), std::string::npos) << events.front();
}

}  // namespace
}  // namespace msvio

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "msvio/eval/evaluate.h"
#include "msvio/io/trajectory_io.h"
#include "msvio/pipeline/dataset_runner.h"
#include "msvio/sim/dataset.h"
#include "scoped_test_data.h"

namespace msvio {
namespace {

// Simulated EuRoC-like room flight, rendered, run through the full monocular pipeline (real
// front-end on rendered images, no oracle), evaluated against the simulator's ground truth.
// Renders the EuRoC-like room flight (cam0 only) for `duration_s` into test_data/<name>; returns
// the folder, or "" after a test failure.
std::string renderRoomFlight(double duration_s, const std::string& name) {
  auto scenario = sim::loadScenario("scenarios/euroc_room.yaml");
  EXPECT_TRUE(scenario.ok()) << scenario.status().message();
  if (!scenario.ok()) return "";
  scenario->opts.duration_s = duration_s;
  scenario->cameras.resize(1);
  scenario->depth.clear();
  const std::string dir = std::string(MSVIO_BINARY_DIR) + "/test_data/" + name;
  std::filesystem::remove_all(dir);
  auto stats = sim::writeSimDataset(*scenario, dir);
  EXPECT_TRUE(stats.ok()) << stats.status().message();
  return stats.ok() ? dir : "";
}

TEST(Estimator, SimulatedRoomFlight) {
  const std::string dir = renderRoomFlight(25.0, "pipeline_room");
  const test::ScopedTestData cleanup(dir);
  ASSERT_FALSE(dir.empty());
  auto reader = openEuroc(dir + "/mav0");
  ASSERT_TRUE(reader.ok()) << reader.status().message();
  auto run = runEstimatorOnDataset(*reader, EstimatorOptions{});
  ASSERT_TRUE(run.ok()) << run.status().message();
  for (const auto& e : run->events) std::printf("event %s\n", e.c_str());
  ASSERT_GT(run->keyframes.size(), 50u);
  auto gt = io::readEurocGroundTruth(dir + "/mav0/state_groundtruth_estimate0/data.csv");
  ASSERT_TRUE(gt.ok()) << gt.status().message();
  eval::EvalOptions eo;
  eo.alignment.method = "4dof";
  auto ev = eval::evaluateTrajectory(run->keyframes, *gt, nullptr, eo);
  ASSERT_TRUE(ev.ok()) << ev.status().message();
  std::printf("keyframes %zu, resets %d, ATE %.4f m, rot %.3f deg, first output at %.2f s\n", run->keyframes.size(),
              run->resets, ev->ate.translation.rmse, ev->ate.rotation.rmse, toSec(run->keyframes.front().t_ns - gt->poses.front().t_ns));
  EXPECT_EQ(run->resets, 0);
  EXPECT_LT(ev->ate.translation.rmse, 0.10);
  EXPECT_LT(ev->ate.rotation.rmse, 1.5);
  // Initialization within 3 s of the onset of motion (the flight moves from t = 0).
  EXPECT_LT(toSec(run->keyframes.front().t_ns - gt->poses.front().t_ns), 3.0);

  // Offline runs are deterministic: `msvio run` twice on the same dataset and options writes the
  // same trajectories, byte for byte. The second run uses a different heap layout (no tcache,
  // small mmap threshold), so results that depend on allocation addresses — e.g. Ceres ordering
  // parameter blocks by pointer — show up here and not only on some other machine.
  const std::string cli = std::string(MSVIO_BINARY_DIR) + "/bin/msvio";
  for (const char* out : {"/runA", "/runB"}) {
    const std::string env =
        std::string(out) == "/runB" ? "GLIBC_TUNABLES=glibc.malloc.tcache_count=0:glibc.malloc.mmap_threshold=4096 " : "";
    const std::string cmd = env + cli + " run --quiet --dataset " + dir + " --out " + dir + out + " 2>/dev/null";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  }
  for (const char* f : {"/trajectory_keyframes.tum", "/trajectory_imu.tum", "/covariance_keyframes.txt"}) {
    std::ifstream a(dir + "/runA" + f), b(dir + "/runB" + f);
    const std::string sa((std::istreambuf_iterator<char>(a)), std::istreambuf_iterator<char>());
    const std::string sb((std::istreambuf_iterator<char>(b)), std::istreambuf_iterator<char>());
    EXPECT_GT(sa.size(), 1000u) << f;
    EXPECT_TRUE(sa == sb) << f << " differs between two runs";
  }
}

// The initialization acceptance rejects a first window solve whose reprojection RMS is far above
// the SfM bundle adjustment's (failure.max_init_rms_ratio): with the ratio set below what any
// attempt reaches, every attempt on a short flight is rejected with that reason and nothing is
// published; with the default, the same flight initializes on the first attempt.
TEST(Estimator, InitializationRejectsAWindowRmsFarAboveTheSfmRms) {
  const std::string dir = renderRoomFlight(3.5, "pipeline_init_rms");
  const test::ScopedTestData cleanup(dir);
  ASSERT_FALSE(dir.empty());
  auto runWith = [&](double ratio, double floor_px) {
    auto reader = openEuroc(dir + "/mav0");
    EXPECT_TRUE(reader.ok()) << reader.status().message();
    EstimatorOptions opt;
    opt.failure.max_init_rms_ratio = ratio;
    opt.failure.max_init_rms_floor_px = floor_px;
    auto run = runEstimatorOnDataset(*reader, opt);
    EXPECT_TRUE(run.ok()) << run.status().message();
    return std::move(*run);
  };
  const DatasetRunResult strict = runWith(0.2, 0.0);
  const auto rejected = std::count_if(strict.events.begin(), strict.events.end(), [](const std::string& e) {
    return e.find("initialization rejected: initial window solve reprojects at") != std::string::npos &&
           e.find("the metric alignment conflicts with the images") != std::string::npos;
  });
  EXPECT_GE(rejected, 5);
  EXPECT_EQ(strict.keyframes.size(), 0u);
  const DatasetRunResult normal = runWith(EstimatorOptions().failure.max_init_rms_ratio,
                                          EstimatorOptions().failure.max_init_rms_floor_px);
  EXPECT_GT(normal.keyframes.size(), 10u);
  EXPECT_EQ(std::count_if(normal.events.begin(), normal.events.end(),
                          [](const std::string& e) { return e.find("initialization rejected") != std::string::npos; }),
            0);
}

}  // namespace
}  // namespace msvio

namespace msvio {
namespace {

// Bad input never crashes and never passes silently: each case returns an error naming the
// problem, and the estimator keeps working on the good data that follows.
TEST(Estimator, BadInputIsRejectedWithAMessage) {
  CameraCalibration cam;  // EuRoC cam0 intrinsics by default
  auto est = Estimator::create(EstimatorOptions{}, Rig::fromCameras({cam}));
  ASSERT_TRUE(est.ok()) << est.status().message();
  cv::Mat image(cam.height, cam.width, CV_8UC1);
  cv::randu(image, 0, 255);
  const Timestamp t0 = 1'000'000'000;
  for (int k = 0; k <= 200; ++k) {
    ImuSample s;
    s.t_ns = t0 + k * 5'000'000;
    s.acc = Eigen::Vector3d(0, 0, 9.81);
    ASSERT_TRUE((*est)->addImu(s).ok());
  }
  ImuSample dup;
  dup.t_ns = t0 + 200 * 5'000'000;
  auto s = (*est)->addImu(dup);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("not after"), std::string::npos) << s.message();
  ImuSample nan_sample;
  nan_sample.t_ns = t0 + 201 * 5'000'000;
  nan_sample.acc.x() = std::nan("");
  s = (*est)->addImu(nan_sample);
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("not finite"), std::string::npos) << s.message();

  ASSERT_TRUE((*est)->addImage({t0 + 500'000'000, 0, image}).ok());
  s = (*est)->addImage({t0 + 400'000'000, 0, image});  // earlier than the last frame
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("not after"), std::string::npos) << s.message();
  s = (*est)->addImage({t0 + 600'000'000, 0, cv::Mat()});  // empty / corrupt image
  EXPECT_FALSE(s.ok());
  s = (*est)->addImage({t0 + 650'000'000, 0, cv::Mat(10, 10, CV_8UC1, cv::Scalar(0))});  // wrong size
  EXPECT_FALSE(s.ok());
  s = (*est)->addImage({t0 - 1, 0, image});  // before the IMU stream
  EXPECT_FALSE(s.ok());
  // A dark frame (lights off) is valid input: accepted, not tracked, reported once.
  // (Pipelined, the default: events come from the back-end thread; flush() waits for them, and
  // a callback may only be replaced while the back-end is idle.)
  std::vector<std::string> events;
  (*est)->flush();
  (*est)->setEventCallback([&](Timestamp, const std::string& e) { events.push_back(e); });
  cv::Mat dark(cam.height, cam.width, CV_8UC1);
  cv::randn(dark, 4.0, 1.5);
  EXPECT_TRUE((*est)->addImage({t0 + 660'000'000, 0, dark}).ok());
  (*est)->flush();
  ASSERT_FALSE(events.empty());
  EXPECT_NE(events.front().find("dark/blank"), std::string::npos) << events.front();
  // Good data still goes through afterwards. flush(): the back-end may still call the event
  // callback for this image, and `events` is destroyed before the estimator (TSan found it).
  EXPECT_TRUE((*est)->addImage({t0 + 700'000'000, 0, image}).ok());
  (*est)->flush();
  EXPECT_EQ((*est)->resets(), 0);
}

}  // namespace
}  // namespace msvio

namespace msvio {
namespace {

// Rig::masks reach each camera's own tracker (issue 13: per-camera masks): a mask of the wrong
// size for camera 1 is refused by camera 1's front-end, a right one is taken.
TEST(Estimator, EachCameraGetsItsOwnMask) {
  CameraCalibration cam;  // 752 x 480
  Rig rig = Rig::fromCameras({cam, cam});
  EstimatorOptions o;
  o.multicamera.mode = MultiCameraMode::kSynchronized;
  rig.masks = {cv::Mat(), cv::Mat(100, 100, CV_8UC1, cv::Scalar(255))};
  auto bad = Estimator::create(o, rig);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("frontend mask of camera 1"), std::string::npos) << bad.status().message();
  rig.masks[1] = cv::Mat(480, 752, CV_8UC1, cv::Scalar(255));
  EXPECT_TRUE(Estimator::create(o, rig).ok());
}

// Pose interpolation (App. F, multicamera.interpolation: pose) has up to four pose blocks per
// landmark residual: refused with the native solver and with online camera calibration.
TEST(Estimator, PoseInterpolationNeedsTheCeresSolver) {
  CameraCalibration cam;
  const Rig rig = Rig::fromCameras({cam, cam});
  EstimatorOptions o;
  o.multicamera.mode = MultiCameraMode::kAsynchronous;
  o.multicamera.interpolation = TrailInterpolation::kPose;
  auto native = Estimator::create(o, rig);
  ASSERT_FALSE(native.ok());
  EXPECT_NE(native.status().message().find("interpolation: pose needs estimator.window.solver: ceres"),
            std::string::npos)
      << native.status().message();
  o.window.solver = WindowSolverType::kCeres;
  EXPECT_TRUE(Estimator::create(o, rig).ok());
  o.window.calibration.estimate_extrinsics = true;
  EXPECT_FALSE(Estimator::create(o, rig).ok());
}

// estimator.aux.flow_camera (docs/aux.md): the downward camera of the auxiliary estimator's flow.
// A camera that does not look down, or one the rig does not have, is refused with the reason;
// -1 picks the camera that looks down (a secondary one beside a forward master gets a stage).
TEST(Estimator, AuxFlowCameraMustExistAndLookDown) {
  CameraCalibration forward, down;
  // forward: z_c = x_b; down: z_c = -z_b (the simulator's presets, docs/sim.md).
  Eigen::Matrix3d R_fwd, R_down;
  R_fwd << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  R_down << 0, -1, 0, -1, 0, 0, 0, 0, -1;
  forward.T_bc = Pose(Eigen::Quaterniond(R_fwd), Eigen::Vector3d(0.1, 0, 0));
  down.T_bc = Pose(Eigen::Quaterniond(R_down), Eigen::Vector3d(0, 0, -0.05));
  Rig rig = Rig::fromCameras({forward, down});
  rig.rangefinder = RangeCalibration{};
  EstimatorOptions o;
  o.odometry.aux.flow_camera = 0;
  auto bad = Estimator::create(o, rig);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("flow_camera 0: its optical axis is 90.0 deg from the body's -z"),
            std::string::npos)
      << bad.status().message();
  o.odometry.aux.flow_camera = 2;
  auto missing = Estimator::create(o, rig);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("flow_camera is 2 but the rig has 2 cameras"), std::string::npos)
      << missing.status().message();
  for (const int c : {-1, 1}) {
    o.odometry.aux.flow_camera = c;
    auto ok = Estimator::create(o, rig);
    ASSERT_TRUE(ok.ok()) << ok.status().message();
    EXPECT_TRUE((*ok)->auxEnabled());
    EXPECT_TRUE((*ok)->usesCamera(1));  // a stage of its own, multicamera.mode off
  }
  // Without a rangefinder there is no auxiliary estimator, so the option is not checked.
  rig.rangefinder.reset();
  o.odometry.aux.flow_camera = 0;
  auto none = Estimator::create(o, rig);
  ASSERT_TRUE(none.ok()) << none.status().message();
  EXPECT_FALSE((*none)->auxEnabled());
  EXPECT_FALSE((*none)->usesCamera(1));
}

}  // namespace
}  // namespace msvio

namespace msvio {
namespace {

// estimator.aux.velocity_source (docs/aux.md, "Depth-aided velocity (7.5)"): depth picks the
// camera the depth is registered to (any orientation) and needs no rangefinder with mode on; a
// rig without a depth stream is refused for depth; auto picks depth only when there is one.
TEST(Estimator, AuxVelocitySourceAndTheDepthCamera) {
  CameraCalibration forward, down;
  Eigen::Matrix3d R_fwd, R_down;
  R_fwd << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  R_down << 0, -1, 0, -1, 0, 0, 0, 0, -1;
  forward.T_bc = Pose(Eigen::Quaterniond(R_fwd), Eigen::Vector3d(0.1, 0, 0));
  down.T_bc = Pose(Eigen::Quaterniond(R_down), Eigen::Vector3d(0, 0, -0.05));
  Rig rig = Rig::fromCameras({forward, down});
  rig.rangefinder = RangeCalibration{};
  EstimatorOptions o;
  o.odometry.aux.velocity_source = AuxVelocitySource::kDepth;
  auto none = Estimator::create(o, rig);
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.status().message().find("velocity_source is depth but the rig has no depth stream"),
            std::string::npos)
      << none.status().message();
  o.odometry.aux.velocity_source = AuxVelocitySource::kAuto;  // no depth: the planar flow's camera
  {
    auto ok = Estimator::create(o, rig);
    ASSERT_TRUE(ok.ok()) << ok.status().message();
    EXPECT_EQ((*ok)->depthCamera(), -1);
    EXPECT_TRUE((*ok)->usesCamera(1));
  }
  DepthCalibration d;
  d.camera_index = 0;  // the forward master, as the thesis' RealSense
  rig.depth.push_back(d);
  for (const auto src : {AuxVelocitySource::kAuto, AuxVelocitySource::kDepth}) {
    o.odometry.aux.velocity_source = src;
    auto ok = Estimator::create(o, rig);
    ASSERT_TRUE(ok.ok()) << ok.status().message();
    EXPECT_EQ((*ok)->depthCamera(), 0);
    EXPECT_FALSE((*ok)->usesCamera(1));  // the downward camera is not needed
  }
  o.odometry.aux.velocity_source = AuxVelocitySource::kPlanarFlow;
  {
    auto ok = Estimator::create(o, rig);
    ASSERT_TRUE(ok.ok()) << ok.status().message();
    EXPECT_EQ((*ok)->depthCamera(), -1);
  }
  o.odometry.aux.velocity_source = AuxVelocitySource::kDepth;
  o.odometry.aux.flow_camera = 1;  // named, but the depth is cam0's
  auto named = Estimator::create(o, rig);
  ASSERT_FALSE(named.ok());
  EXPECT_NE(named.status().message().find("flow_camera 1: the depth-aided velocity needs a depth stream"),
            std::string::npos)
      << named.status().message();
  o.odometry.aux.flow_camera = -1;
  // Without a rangefinder: auto does not run the auxiliary estimator, on does with depth.
  rig.rangefinder.reset();
  {
    auto ok = Estimator::create(o, rig);
    ASSERT_TRUE(ok.ok());
    EXPECT_FALSE((*ok)->auxEnabled());
  }
  o.odometry.aux.mode = AuxMode::kOn;
  {
    auto ok = Estimator::create(o, rig);
    ASSERT_TRUE(ok.ok()) << ok.status().message();
    EXPECT_TRUE((*ok)->auxEnabled());
    EXPECT_EQ((*ok)->depthCamera(), 0);
  }
  o.odometry.aux.velocity_source = AuxVelocitySource::kPlanarFlow;
  auto planar = Estimator::create(o, rig);
  ASSERT_FALSE(planar.ok());
  EXPECT_NE(planar.status().message().find("has no rangefinder"), std::string::npos)
      << planar.status().message();
}

}  // namespace
}  // namespace msvio
