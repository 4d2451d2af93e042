// Simulated datasets: every scenario in scenarios/ loads, renders a short dataset that the EuRoC
// reader reads back without warnings; byte-identical output for the same seed; stamps carry the
// phases and time offsets; oracle observations agree with the written calibration and ground truth.
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "msvio/core/so3.h"
#include "msvio/io/euroc_reader.h"
#include "msvio/io/trajectory_io.h"
#include "msvio/sim/dataset.h"

namespace msvio::sim {
namespace {
namespace fs = std::filesystem;

std::string tmpDir(const std::string& name) {
  const fs::path p = fs::path(MSVIO_BINARY_DIR) / "sim_test_tmp" / name;
  fs::remove_all(p);
  return p.string();
}

/// Makes a scenario cheap for CI: short, small textures (the geometry is unchanged).
void shrink(Scenario* sc, double duration) {
  sc->opts.duration_s = duration;
  for (TextureSpec* t : {&sc->opts.scene.floor, &sc->opts.scene.walls, &sc->opts.scene.ceiling,
                         &sc->opts.scene.clutter, &sc->opts.scene.backdrop}) {
    if (t->type != "image") t->size = std::min(t->size, 256);
  }
  sc->opts.landmarks.count = std::min(sc->opts.landmarks.count, 300);
}

std::string readAll(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

TEST(SimDataset, EveryScenarioRendersAndReadsBackWithoutWarnings) {
  int n = 0;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(fs::path(MSVIO_SOURCE_DIR) / "scenarios")) {
    if (e.path().extension() == ".yaml") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  for (const fs::path& file : files) {
    SCOPED_TRACE(file.string());
    auto sc = loadScenario(file.string());
    ASSERT_TRUE(sc.ok()) << sc.status().message();
    shrink(&*sc, 0.25);
    const std::string out = tmpDir(file.stem().string());
    auto stats = writeSimDataset(*sc, out);
    ASSERT_TRUE(stats.ok()) << stats.status().message();
    auto reader = openEuroc(out);
    ASSERT_TRUE(reader.ok()) << reader.status().message();
    EXPECT_EQ(reader->warnings().size(), 0u) << reader->warningSummary();
    ASSERT_EQ(reader->cameras().size(), sc->cameras.size());
    ASSERT_TRUE(reader->imu().has_value());
    EXPECT_EQ(static_cast<int>(reader->imuSamples().size()), stats->imu_samples);
    if (sc->opts.imu.recorded.empty()) {
      EXPECT_EQ(stats->imu_samples, 51);  // 0.25 s at 200 Hz, both ends
    } else {
      EXPECT_NEAR(stats->imu_samples, 51, 1);  // recorded stamps jitter by ~0.1 µs around the grid
    }
    for (size_t c = 0; c < sc->cameras.size(); ++c) {
      EXPECT_EQ(static_cast<int>(reader->imageTimes(static_cast<int>(c)).size()), stats->frames[c]);
      EXPECT_GE(stats->frames[c], 3);
      // A rendered frame decodes at the calibrated size and is not blank.
      const Timestamp t = reader->imageTimes(static_cast<int>(c)).front();
      const cv::Mat img = cv::imread((fs::path(out) / "mav0" / reader->cameras()[c].name / "data" /
                                      (std::to_string(t) + ".png")).string(), cv::IMREAD_UNCHANGED);
      ASSERT_FALSE(img.empty());
      EXPECT_EQ(img.cols, reader->cameras()[c].width);
      EXPECT_EQ(img.rows, reader->cameras()[c].height);
      cv::Scalar mean, sd;
      cv::meanStdDev(img, mean, sd);
      EXPECT_GT(sd[0], 5.0);
    }
    EXPECT_EQ(reader->depthCameras().size(), sc->depth.size());
    EXPECT_EQ(reader->rangefinder().has_value(), sc->opts.rangefinder.enabled);
    if (sc->opts.rangefinder.enabled) {
      EXPECT_EQ(static_cast<int>(reader->rangeSamples().size()), stats->range_samples);
    }
    auto gt = io::readGroundTruth((fs::path(out) / "mav0").string());
    ASSERT_TRUE(gt.ok()) << gt.status().message();
    EXPECT_EQ(static_cast<int>(gt->poses.size()), stats->imu_samples);
    auto tum = io::readTumTrajectory((fs::path(out) / "groundtruth.tum").string());
    ASSERT_TRUE(tum.ok());
    EXPECT_EQ(tum->size(), gt->poses.size());
    ++n;
  }
  EXPECT_GE(n, 10);
}

TEST(SimDataset, SameSeedGivesByteIdenticalDataset) {
  auto sc = loadScenario(std::string(MSVIO_SOURCE_DIR) + "/scenarios/lights_off.yaml");
  ASSERT_TRUE(sc.ok()) << sc.status().message();
  shrink(&*sc, 0.3);
  const std::string a = tmpDir("det_a"), b = tmpDir("det_b"), c = tmpDir("det_c");
  ASSERT_TRUE(writeSimDataset(*sc, a).ok());
  ASSERT_TRUE(writeSimDataset(*sc, b, /*async_write=*/false).ok());  // inline PNG writing: same bytes
  sc->opts.seed += 1;
  ASSERT_TRUE(writeSimDataset(*sc, c).ok());
  int files = 0, differ_c = 0;
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), a);
    ASSERT_TRUE(fs::exists(fs::path(b) / rel)) << rel;
    EXPECT_EQ(readAll(e.path()), readAll(fs::path(b) / rel)) << rel;
    if (fs::exists(fs::path(c) / rel) && readAll(e.path()) != readAll(fs::path(c) / rel)) ++differ_c;
    ++files;
  }
  EXPECT_GT(files, 20);
  EXPECT_GT(differ_c, 10);  // another seed changes noise and images
}

TEST(SimDataset, StampsCarryPhaseAndTimeOffset) {
  auto sc = loadScenario(std::string(MSVIO_SOURCE_DIR) + "/scenarios/async_rig_forward_down.yaml");
  ASSERT_TRUE(sc.ok()) << sc.status().message();
  shrink(&*sc, 0.5);
  const std::string out = tmpDir("async");
  auto stats = writeSimDataset(*sc, out);
  ASSERT_TRUE(stats.ok());
  auto reader = openEuroc(out);
  ASSERT_TRUE(reader.ok());
  const auto& t0 = reader->imageTimes(0);
  const auto& t1 = reader->imageTimes(1);
  ASSERT_EQ(t0.size(), 11u);  // 20 Hz over 0.5 s, both ends
  ASSERT_EQ(t1.size(), 8u);   // 15 Hz from 13 ms: 0.013 + k/15 <= 0.5
  const Timestamp origin = sc->opts.time_origin_ns;
  EXPECT_EQ(reader->cameras()[1].time_offset_ns, 4'000'000);
  for (size_t k = 0; k < t0.size(); ++k) EXPECT_EQ(t0[k], origin + static_cast<Timestamp>(k) * 50'000'000);
  for (size_t k = 0; k < t1.size(); ++k) {
    // t_cam = t_imu − offset, t_imu = origin + phase + k / rate.
    EXPECT_EQ(t1[k], origin + 13'000'000 + std::llround(k * 1e9 / 15.0) - 4'000'000) << k;
  }
}

TEST(SimDataset, OracleObservationsMatchCalibrationAndGroundTruth) {
  auto sc = loadScenario(std::string(MSVIO_SOURCE_DIR) + "/scenarios/room_circle.yaml");
  ASSERT_TRUE(sc.ok());
  shrink(&*sc, 0.5);
  const std::string out = tmpDir("oracle");
  auto stats = writeSimDataset(*sc, out);
  ASSERT_TRUE(stats.ok());
  EXPECT_GT(stats->observations, 300);
  auto reader = openEuroc(out);
  ASSERT_TRUE(reader.ok());
  auto gt = io::readGroundTruth((fs::path(out) / "mav0").string());
  ASSERT_TRUE(gt.ok());
  std::map<Timestamp, Pose> T_wb;
  for (const auto& p : gt->poses) T_wb[p.t_ns] = p.pose;
  std::vector<Eigen::Vector3d> lm;
  {
    std::ifstream f(fs::path(out) / "landmarks.csv");
    std::string line;
    std::getline(f, line);
    while (std::getline(f, line)) {
      Eigen::Vector3d p;
      int id;
      ASSERT_EQ(std::sscanf(line.c_str(), "%d,%lf,%lf,%lf", &id, &p.x(), &p.y(), &p.z()), 4);
      ASSERT_EQ(id, static_cast<int>(lm.size()));
      lm.push_back(p);
    }
  }
  std::vector<Camera> cams;
  for (const auto& c : reader->cameras()) cams.push_back(Camera::create(c).value());
  std::ifstream f(fs::path(out) / "observations.csv");
  std::string line;
  std::getline(f, line);
  int checked = 0;
  double worst_px = 0, worst_depth = 0;
  while (std::getline(f, line)) {
    long long t;
    int cam, id;
    double u, v, d;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lld,%d,%d,%lf,%lf,%lf", &t, &cam, &id, &u, &v, &d), 6);
    const CameraCalibration& c = reader->cameras()[static_cast<size_t>(cam)];
    const auto it = T_wb.find(t + c.time_offset_ns);
    ASSERT_NE(it, T_wb.end());  // frames at 20 Hz coincide with 200 Hz ground-truth rows
    const Eigen::Vector3d X_c = (it->second * c.T_bc).inverse() * lm[static_cast<size_t>(id)];
    const auto uv = cams[static_cast<size_t>(cam)].project(X_c);
    ASSERT_TRUE(uv.has_value());
    worst_px = std::max(worst_px, (*uv - Eigen::Vector2d(u, v)).norm());
    worst_depth = std::max(worst_depth, std::abs(X_c.z() - d));
    ++checked;
  }
  EXPECT_EQ(checked, stats->observations);
  // Written GT is rounded to shortest-round-trip doubles: agreement to ~1e-9 px.
  EXPECT_LT(worst_px, 1e-6);
  EXPECT_LT(worst_depth, 1e-9);
}

TEST(SimDataset, ScenarioErrorsNameFileAndKey) {
  const std::string dir = tmpDir("bad");
  fs::create_directories(dir);
  const std::string p = dir + "/bad.yaml";
  {
    std::ofstream f(p);
    f << "name: bad\nduration_s: 1.0\ncameras:\n  - {name: cam0, fx: -3.0}\n";
  }
  auto sc = loadScenario(p);
  ASSERT_FALSE(sc.ok());
  EXPECT_NE(sc.status().message().find("bad.yaml"), std::string::npos) << sc.status().message();
  EXPECT_NE(sc.status().message().find("fx"), std::string::npos) << sc.status().message();
  EXPECT_NE(sc.status().message().find("cameras[0]"), std::string::npos) << sc.status().message();
  {
    std::ofstream f(p);
    f << "name: bad\nscene: {type: room, colour: red}\n";
  }
  sc = loadScenario(p);
  ASSERT_FALSE(sc.ok());
  EXPECT_NE(sc.status().message().find("scene.colour"), std::string::npos) << sc.status().message();
}

}  // namespace
}  // namespace msvio::sim
