// Scenario values are validated like config values: ranges with file:line and key, unknown keys
// with their own line (docs/sim.md, "Limits").
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "msvio/sim/scenario.h"

namespace msvio::sim {
namespace {

namespace fs = std::filesystem;

class ScenarioFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(MSVIO_BINARY_DIR) / "sim_test_tmp" /
           ("scenario_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  /// Writes `text` as a scenario and loads it; returns the error message ("" when it loads).
  std::string loadError(const std::string& text) {
    path_ = (dir_ / "s.yaml").string();
    std::ofstream(path_) << text;
    auto sc = loadScenario(path_);
    return sc.ok() ? "" : sc.status().message();
  }
  bool has(const std::string& msg, const std::string& part) const {
    return msg.find(part) != std::string::npos;
  }
  fs::path dir_;
  std::string path_;
};

TEST_F(ScenarioFile, AbsurdImuRateIsRejectedWithFileLineAndKey) {
  // 1e10 Hz rounded the period to 0 ns and wrote a dataset with 0 IMU samples.
  const std::string e = loadError("name: x\nduration_s: 2.0\nimu:\n  rate_hz: 1e10\n");
  EXPECT_TRUE(has(e, path_ + ":4: key 'imu.rate_hz'")) << e;
  EXPECT_TRUE(has(e, "10000")) << e;  // the bound is in the message
  EXPECT_EQ(loadError("name: x\nduration_s: 2.0\nimu:\n  rate_hz: 10000\n"), "");
  EXPECT_TRUE(has(loadError("imu: {rate_hz: 0.5}\n"), "key 'imu.rate_hz'"));
}

TEST_F(ScenarioFile, OtherRatesDurationsAndNoiseHaveBounds) {
  std::string e = loadError("cameras:\n  - {name: cam0}\n  - {name: cam1, rate_hz: 5000}\n");
  EXPECT_TRUE(has(e, path_ + ":3: key 'rate_hz'") && has(e, "cameras[1]")) << e;
  e = loadError("rangefinder: {enabled: true, rate_hz: 1e6}\n");
  EXPECT_TRUE(has(e, ":1: key 'rangefinder.rate_hz'")) << e;
  e = loadError("duration_s: 1e7\n");
  EXPECT_TRUE(has(e, ":1: key 'duration_s'")) << e;
  e = loadError("imu:\n  acc_noise_density: 50\n");
  EXPECT_TRUE(has(e, ":2: key 'imu.acc_noise_density'")) << e;
  e = loadError("imu:\n  gyro_random_walk: 3\n");
  EXPECT_TRUE(has(e, ":2: key 'imu.gyro_random_walk'")) << e;
  // Each bound alone allows a day at 10 kHz; together that is 8.6e8 samples: refused.
  e = loadError("duration_s: 86400\nimu: {rate_hz: 10000}\n");
  EXPECT_TRUE(has(e, "IMU samples")) << e;
  EXPECT_EQ(loadError("duration_s: 3600\nimu: {rate_hz: 1000}\n"), "");
}

TEST_F(ScenarioFile, UnknownTopLevelKeyKeepsItsLine) {
  // Top-level keys used to be copied into a fresh map, which lost their marks.
  const std::string e = loadError("name: x\nduration_s: 2.0\n\nduraton_s: 3.0\n");
  EXPECT_TRUE(has(e, path_ + ":4: unknown key 'duraton_s'")) << e;
  EXPECT_TRUE(has(e, "did you mean 'duration_s'")) << e;
  // Nested and list keys keep theirs too.
  EXPECT_TRUE(has(loadError("imu:\n  rate: 200\n"), path_ + ":2: unknown key 'imu.rate'"));
  EXPECT_TRUE(
      has(loadError("name: x\ncameras:\n  - {name: cam0, fxx: 3}\n"), path_ + ":3: unknown key 'fxx'"));
}

}  // namespace
}  // namespace msvio::sim
