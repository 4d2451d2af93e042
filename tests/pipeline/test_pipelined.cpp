// The pipelined offline mode (front-end on the caller's thread, back-end on a second thread one
// image behind) must give exactly the sequential mode's results: every published state,
// covariance, IMU-rate pose, event (in order), segment and returned error, bit for bit. The
// flight has what couples the back-end to the front-end: initialization, a blackout that ends
// in a visual-outage reset (the gyro bias of the rotation prediction drops to zero),
// re-initialization and segment chaining; plus bad input of every kind.
#include <gtest/gtest.h>

#include "msvio/pipeline/app_config.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "msvio/io/config.h"
#include "msvio/io/euroc_reader.h"
#include "msvio/io/rig_io.h"
#include "msvio/io/tum_rgbd_reader.h"
#include "msvio/pipeline/dataset_runner.h"
#include "msvio/sim/dataset.h"
#include "scoped_test_data.h"

namespace msvio {
namespace {

// The `msvio` configuration file layout (dataset + estimator sections), as the CLI reads it.
using RunConfig = AppConfig;

/// Renders the lights-off flight (14 s: light out 4.5-5.2 s and 7.5-10.5 s; the long blackout
/// is a failure, the estimator re-initializes after it) into a folder of this test's own (ctest
/// runs the tests of this file as separate, possibly concurrent processes).
std::string renderFlight(const std::string& name) {
  {
    const std::string d = std::string(MSVIO_BINARY_DIR) + "/test_data/pipeline_pipelined_" + name;
    std::filesystem::remove_all(d);
    auto sc = sim::loadScenario("scenarios/lights_off.yaml");
    EXPECT_TRUE(sc.ok()) << sc.status().message();
    sc->opts.duration_s = 14.0;
    sc->cameras.resize(1);
    sc->depth.clear();
    sc->opts.landmarks.enabled = false;
    sc->cameras[0].render.exposure_schedule = {4.5, 0.0, 5.2, 1.0, 7.5, 0.0, 10.5, 1.0};
    auto stats = sim::writeSimDataset(*sc, d);
    EXPECT_TRUE(stats.ok()) << stats.status().message();
    return d;
  }
}

RunConfig simRig(bool pipelined) {
  RunConfig cfg;
  Status s = loadOptionsFile("config/sim_rig.yaml", cfg);
  EXPECT_TRUE(s.ok()) << s.message();
  cfg.estimator.pipelined = pipelined;
  return cfg;
}

std::string poseLine(Timestamp t, const NavState& x, int segment, EstimatorStatus st) {
  return fmt::format("{} {} {:a} {:a} {:a} {:a} {:a} {:a} {:a} {:a} {:a} {:a} {}", t, segment, x.p.x(), x.p.y(), x.p.z(),
                     x.q.w(), x.q.x(), x.q.y(), x.q.z(), x.v.x(), x.v.y(), x.v.z(), toString(st));
}

/// Everything an estimator hands out, as exact (hex-float) text, in the order it was handed out.
struct Record {
  std::vector<std::string> keyframes, imu, events, errors, segments;
  int resets = 0;
};

Record feedDirectly(const std::string& dir, bool pipelined) {
  auto reader = openEuroc(dir + "/mav0");
  EXPECT_TRUE(reader.ok()) << reader.status().message();
  auto est = Estimator::create(simRig(pipelined).estimator, rigFromDataset(*reader));
  EXPECT_TRUE(est.ok()) << est.status().message();
  Record r;
  (*est)->setKeyframeCallback([&](const OdometryOutput& o) {
    std::string line = poseLine(o.t_ns, o.state, o.segment, o.status);
    for (int i = 0; i < o.covariance.size(); ++i) line += fmt::format(" {:a}", o.covariance.data()[i]);
    r.keyframes.push_back(line);
  });
  (*est)->setImuRateCallback([&](const OdometryOutput& o) { r.imu.push_back(poseLine(o.t_ns, o.state, o.segment, o.status)); });
  (*est)->setEventCallback([&](Timestamp t, const std::string& e) { r.events.push_back(fmt::format("{}: {}", t, e)); });
  LoadedMeasurement m;
  int imu_n = 0, image_n = 0;
  ImuSample last_imu;
  ImageFrame last_image;
  auto check = [&](const Status& s, const std::string& what) {
    if (!s.ok()) r.errors.push_back(what + ": " + s.message());
  };
  while (reader->nextLoaded(m)) {
    if (const auto* imu = std::get_if<ImuSample>(&m)) {
      check((*est)->addImu(*imu), fmt::format("imu {}", imu_n));
      if (imu_n == 500) check((*est)->addImu(*imu), "duplicate imu");  // rejected
      if (imu_n == 900) {
        ImuSample bad = *imu;
        bad.t_ns += 1'000'000;
        bad.acc.x() = std::nan("");
        check((*est)->addImu(bad), "nan imu");  // rejected
      }
      last_imu = *imu;
      ++imu_n;
    } else if (const auto* img = std::get_if<ImageFrame>(&m)) {
      check((*est)->addImage(*img), fmt::format("image {}", image_n));
      if (image_n == 60) check((*est)->addImage(last_image), "old image");  // out of order: rejected
      if (image_n == 70) {
        ImageFrame small = *img;
        small.t_ns += 1'000'000;
        small.image = cv::Mat(10, 10, CV_8UC1, cv::Scalar(0));
        check((*est)->addImage(small), "small image");  // wrong size: rejected
      }
      last_image = *img;
      ++image_n;
    }
  }
  (*est)->flush();
  for (const auto& s : (*est)->segments()) {
    r.segments.push_back(fmt::format("{} {} {} {} {} {}", s.index, s.t_begin_ns, s.t_end_ns, s.t_reset_ns, s.keyframes,
                                     s.end_reason));
  }
  r.resets = (*est)->resets();
  return r;
}

void expectSame(const std::vector<std::string>& a, const std::vector<std::string>& b, const char* what) {
  EXPECT_EQ(a.size(), b.size()) << what;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    if (a[i] != b[i]) {
      ADD_FAILURE() << what << " " << i << " differs:\n  sequential: " << a[i].substr(0, 200)
                    << "\n  pipelined:  " << b[i].substr(0, 200);
      return;
    }
  }
}

TEST(Pipelined, SameOutputsEventsAndErrorsAsSequential) {
  const std::string dir = renderFlight("direct");
  const test::ScopedTestData cleanup(dir);
  const Record seq = feedDirectly(dir, false), piped = feedDirectly(dir, true);
  std::printf("sequential: %zu keyframe states, %zu IMU-rate poses, %zu events, %zu errors, %zu segments, %d resets\n",
              seq.keyframes.size(), seq.imu.size(), seq.events.size(), seq.errors.size(), seq.segments.size(),
              seq.resets);
  // The flight must exercise what couples the stages, or the equality proves little.
  ASSERT_GT(seq.keyframes.size(), 60u);
  ASSERT_GE(seq.segments.size(), 2u);
  ASSERT_GE(seq.resets, 1);
  ASSERT_GT(seq.imu.size(), 1000u);
  EXPECT_EQ(seq.errors.size(), 4u);  // the four injected bad measurements, nothing else
  expectSame(seq.keyframes, piped.keyframes, "keyframe state");
  expectSame(seq.imu, piped.imu, "IMU-rate state");
  expectSame(seq.events, piped.events, "event");
  expectSame(seq.errors, piped.errors, "returned error");
  expectSame(seq.segments, piped.segments, "segment");
  EXPECT_EQ(seq.resets, piped.resets);
}

// Through the dataset runner (prefetch thread, image decoding, input errors merged into the
// event list): a damaged image file gives the same event order in both modes.
TEST(Pipelined, DatasetRunnerSameAsSequentialWithADamagedImage) {
  const std::string dir = renderFlight("runner");
  const test::ScopedTestData cleanup(dir);
  // Truncate one frame's PNG (a copy of the dataset is not needed: both runs read the same files).
  std::vector<std::filesystem::path> pngs;
  for (const auto& e : std::filesystem::directory_iterator(dir + "/mav0/cam0/data")) pngs.push_back(e.path());
  std::sort(pngs.begin(), pngs.end());
  ASSERT_GT(pngs.size(), 100u);
  std::filesystem::resize_file(pngs[40], 1000);
  auto runOnce = [&](bool pipelined, const DatasetRunSinks& sinks = {}) {
    const RunConfig cfg = simRig(pipelined);
    auto reader = openDataset(dir, cfg.dataset);
    EXPECT_TRUE(reader.ok()) << reader.status().message();
    auto run = runEstimatorOnDataset(*reader, cfg.estimator, nullptr, 1.0, sinks);
    EXPECT_TRUE(run.ok()) << run.status().message();
    return std::move(*run);
  };
  const DatasetRunResult seq = runOnce(false), piped = runOnce(true);
  // Streamed to sinks (what `msvio run` does): the same outputs, none kept in the result.
  std::vector<OdometryOutput> streamed_kf, streamed_imu;
  std::vector<KeyframeTiming> streamed_timing;
  DatasetRunSinks sinks;
  sinks.keyframe = [&](const OdometryOutput& o) { streamed_kf.push_back(o); };
  sinks.imu_rate = [&](const OdometryOutput& o) { streamed_imu.push_back(o); };
  sinks.timing = [&](const KeyframeTiming& t) { streamed_timing.push_back(t); };
  const DatasetRunResult streamed = runOnce(true, sinks);
  EXPECT_TRUE(streamed.keyframes.empty() && streamed.covariances.empty() && streamed.imu_rate.empty());
  EXPECT_TRUE(streamed.timings.empty());
  ASSERT_EQ(streamed_timing.size(), piped.timings.size());
  for (size_t i = 0; i < streamed_timing.size(); ++i) {
    EXPECT_EQ(streamed_timing[i].t_ns, piped.timings[i].t_ns);
    EXPECT_EQ(streamed_timing[i].features, piped.timings[i].features);
  }
  // The medians are kept either way, over every keyframe.
  EXPECT_EQ(streamed.timing_stats.total_ms.count(), streamed_timing.size());
  EXPECT_EQ(piped.timing_stats.total_ms.count(), piped.timings.size());
  EXPECT_GT(streamed.timing_stats.total_ms.median(), 0.0);
  EXPECT_EQ(streamed.keyframes_published, piped.keyframes.size());
  EXPECT_EQ(streamed.imu_rate_published, piped.imu_rate.size());
  EXPECT_EQ(piped.keyframes_published, piped.keyframes.size());
  ASSERT_EQ(streamed_kf.size(), piped.keyframes.size());
  for (size_t i = 0; i < streamed_kf.size(); ++i) {
    EXPECT_EQ(streamed_kf[i].t_ns, piped.keyframes[i].t_ns);
    EXPECT_TRUE(streamed_kf[i].state.p == piped.keyframes[i].pose.p) << i;
    EXPECT_TRUE(Eigen::MatrixXd(streamed_kf[i].covariance.topLeftCorner(6, 6)) == piped.covariances[i]) << i;
  }
  ASSERT_EQ(streamed_imu.size(), piped.imu_rate.size());
  for (size_t i = 0; i < streamed_imu.size(); ++i) {
    EXPECT_TRUE(streamed_imu[i].state.p == piped.imu_rate[i].pose.p) << i;
  }
  EXPECT_EQ(seq.input_errors, 1);
  EXPECT_EQ(seq.input_errors, piped.input_errors);
  ASSERT_EQ(seq.keyframes.size(), piped.keyframes.size());
  ASSERT_GT(seq.keyframes.size(), 60u);
  for (size_t i = 0; i < seq.keyframes.size(); ++i) {
    EXPECT_EQ(seq.keyframes[i].t_ns, piped.keyframes[i].t_ns);
    EXPECT_TRUE(seq.keyframes[i].pose.p == piped.keyframes[i].pose.p) << i;
    EXPECT_TRUE(seq.keyframes[i].pose.q.coeffs() == piped.keyframes[i].pose.q.coeffs()) << i;
    EXPECT_TRUE(seq.covariances[i] == piped.covariances[i]) << i;
    EXPECT_TRUE(seq.velocities[i] == piped.velocities[i]) << i;
  }
  ASSERT_EQ(seq.imu_rate.size(), piped.imu_rate.size());
  for (size_t i = 0; i < seq.imu_rate.size(); ++i) {
    EXPECT_TRUE(seq.imu_rate[i].pose.p == piped.imu_rate[i].pose.p) << i;
  }
  expectSame(seq.events, piped.events, "event");
  EXPECT_TRUE(std::any_of(seq.events.begin(), seq.events.end(),
                          [](const std::string& e) { return e.rfind("input: ", 0) == 0 && e.find("cannot be decoded") != std::string::npos; }));
  ASSERT_EQ(seq.timings.size(), piped.timings.size());
  for (size_t i = 0; i < seq.timings.size(); ++i) {
    EXPECT_EQ(seq.timings[i].t_ns, piped.timings[i].t_ns);
    EXPECT_EQ(seq.timings[i].features, piped.timings[i].features);
    EXPECT_EQ(seq.timings[i].reprojection_rms_px, piped.timings[i].reprojection_rms_px);
  }
}

}  // namespace
}  // namespace msvio
