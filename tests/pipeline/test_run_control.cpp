// Thread boundaries and run control (issue 11): an exception on the estimator's back-end thread
// (here a throwing keyframe sink, the user code that runs there) becomes a reset with its
// message in every mode instead of std::terminate; a stop request ends a run early with what it
// had processed; IMU readings beyond the sensor's physical range are rejected.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "msvio/io/euroc_reader.h"
#include "msvio/pipeline/dataset_runner.h"
#include "realtime_speed.h"
#include "msvio/sim/dataset.h"

namespace msvio {
namespace {

/// A rendered 3.5 s room flight (cam0), one per test process.
std::string flight(const std::string& name) {
  const std::string dir = std::string(MSVIO_BINARY_DIR) + "/test_data/run_control_" + name;
  std::filesystem::remove_all(dir);
  auto scenario = sim::loadScenario("scenarios/euroc_room.yaml");
  EXPECT_TRUE(scenario.ok()) << scenario.status().message();
  scenario->opts.duration_s = 3.5;
  scenario->opts.landmarks.enabled = false;
  scenario->cameras.resize(1);
  scenario->depth.clear();
  auto stats = sim::writeSimDataset(*scenario, dir);
  EXPECT_TRUE(stats.ok()) << stats.status().message();
  return dir;
}

int countEvents(const DatasetRunResult& r, const std::string& what) {
  return static_cast<int>(std::count_if(r.events.begin(), r.events.end(),
                                        [&](const std::string& e) { return e.find(what) != std::string::npos; }));
}

TEST(RunControl, ThrowingBackEndStepBecomesAResetInEveryMode) {
  const std::string dir = flight("throw");
  struct Mode {
    const char* name;
    bool pipelined, realtime;
  };
  std::vector<DatasetRunResult> results;
  for (const Mode& m : {Mode{"sequential", false, false}, Mode{"pipelined", true, false}, Mode{"realtime", true, true}}) {
    SCOPED_TRACE(m.name);
    auto reader = openEuroc(dir + "/mav0");
    ASSERT_TRUE(reader.ok()) << reader.status().message();
    EstimatorOptions opt;
    opt.pipelined = m.pipelined;
    opt.realtime = m.realtime;
    int calls = 0, kept = 0;
    DatasetRunSinks sinks;
    // Runs on the back-end thread when pipelined or real-time.
    sinks.keyframe = [&](const OdometryOutput&) {
      if (++calls == 3) throw std::runtime_error("the sink's disk is full");
      ++kept;
    };
    auto r = runEstimatorOnDataset(*reader, opt, nullptr, test::realtimeTestSpeed(4.0), sinks);
    ASSERT_TRUE(r.ok()) << r.status().message();
    for (const auto& e : r->events) std::printf("%s: event %s\n", m.name, e.c_str());
    EXPECT_EQ(countEvents(*r, "reset: back-end error: the sink's disk is full"), 1);
    EXPECT_GE(r->resets, 1);
    EXPECT_GT(kept, 5) << "re-initialized and published again after the reset";
    EXPECT_EQ(r->final_status, EstimatorStatus::kTracking);
    results.push_back(std::move(*r));
  }
  // Offline, pipelined and sequential stay identical, the exception included.
  EXPECT_EQ(results[0].events, results[1].events);
  EXPECT_EQ(results[0].keyframes_published, results[1].keyframes_published);
}

TEST(RunControl, StopRequestEndsTheRunWithWhatItProcessed) {
  const std::string dir = flight("stop");
  auto reader = openEuroc(dir + "/mav0");
  ASSERT_TRUE(reader.ok()) << reader.status().message();
  const size_t total = reader->size();
  std::atomic<int> polls{0};
  auto r = runEstimatorOnDataset(*reader, EstimatorOptions{}, nullptr, 1.0, {},
                                 [&] { return ++polls > static_cast<int>(total / 2); });
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r->interrupted);
  EXPECT_TRUE(r->stream_failure.empty());
  // Half the stream (1.75 s of the flight) was handed over and processed to the end: the
  // keyframe states of those 1.75 s, no more (the flight initializes at ~0.9 s).
  EXPECT_EQ(static_cast<size_t>(r->images + r->imu_samples), total / 2);
  EXPECT_GT(r->keyframes.size(), 3u);
  EXPECT_LT(r->keyframes.back().t_ns, Timestamp{2'800'000'000});

  reader->rewind();
  auto full = runEstimatorOnDataset(*reader, EstimatorOptions{});
  ASSERT_TRUE(full.ok());
  EXPECT_FALSE(full->interrupted);
  // Offline determinism: the stopped run is a prefix of the full one.
  ASSERT_LT(r->keyframes.size(), full->keyframes.size());
  for (size_t i = 0; i < r->keyframes.size(); ++i) {
    EXPECT_EQ(r->keyframes[i].t_ns, full->keyframes[i].t_ns);
    EXPECT_TRUE(r->keyframes[i].pose.p == full->keyframes[i].pose.p) << i;
  }
}

TEST(RunControl, ImuReadingsBeyondThePhysicalRangeAreRejected) {
  CameraCalibration cam;
  EstimatorOptions opt;
  opt.pipelined = false;
  auto est = Estimator::create(opt, Rig::fromCameras({cam}));
  ASSERT_TRUE(est.ok()) << est.status().message();
  ImuSample s;
  s.t_ns = 1'000'000'000;
  s.acc = Eigen::Vector3d(0, 150, 9.81);  // 15 g: within the default ±160 m/s^2
  s.gyro = Eigen::Vector3d(-34, 0, 0);
  EXPECT_TRUE((*est)->addImu(s).ok());
  s.t_ns += 5'000'000;
  s.acc.y() = 1e300;
  Status st = (*est)->addImu(s);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("accelerometer (0, 1e+300, 9.81) m/s^2 exceeds imu.max_acc_m_s2 = 160"),
            std::string::npos)
      << st.message();
  s.acc.y() = 0;
  s.gyro.z() = 36;
  st = (*est)->addImu(s);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.message().find("gyroscope (-34, 0, 36) rad/s exceeds imu.max_gyro_rad_s = 35"), std::string::npos)
      << st.message();
  s.gyro.z() = 0;
  EXPECT_TRUE((*est)->addImu(s).ok());  // the rejected samples left nothing behind

  // The bound is a configuration value: a sensor with a wider range raises it.
  opt.imu.max_acc_m_s2 = 2000;
  auto wide = Estimator::create(opt, Rig::fromCameras({cam}));
  ASSERT_TRUE(wide.ok());
  s.acc.y() = 1000;
  EXPECT_TRUE((*wide)->addImu(s).ok());
  opt.imu.max_acc_m_s2 = 5;  // below gravity: a sensor that could not measure it at rest
  EXPECT_FALSE(Estimator::create(opt, Rig::fromCameras({cam})).ok());
}

}  // namespace
}  // namespace msvio
