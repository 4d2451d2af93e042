// The real static EuRoC clip (../shared/data/euroc_v101_static, 4.85 s on the ground, motors
// spinning up) through `msvio run` with the EuRoC presets, which turn the range-less rest mode on
// (estimator.aux.rest, docs/aux.md "Rest without a rangefinder"): the final stream
// (trajectory_imu.tum, odometry.csv) starts at the first IMU sample and stays within 1 mm of the
// start (the bound; OpenVINS with zero-velocity updates drifts 8 mm in 2.7 s there).
// Mono: the primary waits for motion and estimates nothing, the rows are the held pose. Stereo:
// the primary initializes at rest (its own IMU-rate output moved 3.2 mm before the rest mode);
// the rows stay the held pose, with the primary's roll and pitch.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "msvio/io/trajectory_io.h"
#include "pipeline/cli_test_util.h"

namespace msvio {
namespace {

namespace fs = std::filesystem;

const char* const kClip = "../shared/data/euroc_v101_static";
constexpr Timestamp kFirstImu = 1403715273262142976;  // mav0/imu0/data.csv, first row
constexpr size_t kImuRows = 971;

struct Row {
  Timestamp t = 0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  std::string source, state;
};

std::vector<Row> readOdometryCsv(const fs::path& path) {
  std::vector<Row> rows;
  for (const std::string& line : test::readLines(path)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) f.push_back(c);
    if (f.size() != 14) {
      ADD_FAILURE() << path << ": " << line;
      continue;
    }
    Row r;
    r.t = std::stoll(f[0]);
    r.p = Eigen::Vector3d(std::stod(f[1]), std::stod(f[2]), std::stod(f[3]));
    r.source = f[11];
    r.state = f[12];
    rows.push_back(r);
  }
  return rows;
}

struct StaticRun {
  std::vector<Row> rows;
  nlohmann::json summary;
  std::string log;
  double max_distance_m = -1.0;
};

StaticRun runPreset(const std::string& preset) {
  StaticRun r;
  const fs::path out = fs::path(MSVIO_BINARY_DIR) / "test_data" / ("rest_static_" + preset);
  fs::remove_all(out);
  fs::create_directories(out.parent_path());
  const test::Exec e = test::runMsvio(
      {"run", "--quiet", "--config", "config/" + preset + ".yaml", "--dataset", kClip, "--out", out.string()},
      out.string());
  r.log = e.out + e.err;
  EXPECT_EQ(e.code, 0) << r.log;
  r.summary = test::expectValidRun(out, /*final_stream=*/true);
  r.rows = readOdometryCsv(out / "odometry.csv");
  auto imu = io::readTumTrajectory((out / "trajectory_imu.tum").string());
  EXPECT_TRUE(imu.ok());
  if (imu.ok()) {
    EXPECT_EQ(imu->size(), r.rows.size()) << "trajectory_imu.tum holds the same rows";
  }
  if (!r.rows.empty()) {
    r.max_distance_m = 0.0;
    for (const Row& row : r.rows) r.max_distance_m = std::max(r.max_distance_m, (row.p - r.rows.front().p).norm());
  }
  return r;
}

void expectHeldFromTheFirstSample(const StaticRun& r, const char* name) {
  ASSERT_EQ(r.rows.size(), kImuRows) << "a row for every IMU sample";
  EXPECT_EQ(r.rows.front().t, kFirstImu);
  int rest = 0;
  for (const Row& row : r.rows) rest += row.state == "rest" && row.source == "aux";
  std::printf("static clip, %s: %zu rows from the first IMU sample, %d at rest, largest distance from the start "
              "%.6f m\n",
              name, r.rows.size(), rest, r.max_distance_m);
  EXPECT_EQ(rest, static_cast<int>(kImuRows));
  // The bound is 1 mm; the pose is held (measured: 0).
  EXPECT_LT(r.max_distance_m, 1e-6);
}

TEST(RestWithoutRange, StaticEurocClipMonoPreset) {
  ASSERT_TRUE(fs::is_directory(kClip)) << kClip;
  const StaticRun r = runPreset("euroc_mono");
  EXPECT_NE(r.log.find("the primary estimator estimated no state"), std::string::npos) << r.log;
  EXPECT_EQ(r.summary.value("keyframes_published", -1), 0);
  expectHeldFromTheFirstSample(r, "mono preset");
}

TEST(RestWithoutRange, StaticEurocClipStereoPreset) {
  ASSERT_TRUE(fs::is_directory(kClip)) << kClip;
  const StaticRun r = runPreset("euroc_stereo");
  EXPECT_NE(r.summary.value("events", nlohmann::json::array()).dump().find("initialized at rest"), std::string::npos);
  EXPECT_GT(r.summary.value("keyframes_published", 0), 20);
  expectHeldFromTheFirstSample(r, "stereo preset");
}

}  // namespace
}  // namespace msvio
