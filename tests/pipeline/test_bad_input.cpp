// Bad input at the dataset level: a short rendered room flight (real front-end on rendered
// images) is copied and corrupted — a truncated image, a deleted image, a camera row stamped
// earlier than its predecessor, a 0.5 s hole in the IMU stream — and run end to end. Each fault
// must be reported with a message naming it, and the run must go on to a usable trajectory.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "msvio/eval/evaluate.h"
#include "msvio/io/euroc_reader.h"
#include "msvio/io/trajectory_io.h"
#include "msvio/pipeline/dataset_runner.h"
#include "msvio/sim/dataset.h"

namespace msvio {
namespace {

namespace fs = std::filesystem;

constexpr Timestamp kT0 = 1'000'000'000;  // the simulator's time origin [ns]

class BadInput : public ::testing::Test {
 protected:
  // Each test renders its own clean flight: ctest runs every test as its own process, possibly
  // in parallel, so a dataset shared between tests would be written twice at the same time.
  void SetUp() override {
    base_ = std::string(MSVIO_BINARY_DIR) + "/test_data/pipeline_bad_input_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name();
    auto scenario = sim::loadScenario("scenarios/euroc_room.yaml");
    ASSERT_TRUE(scenario.ok()) << scenario.status().message();
    scenario->opts.duration_s = 10.0;
    scenario->opts.landmarks.enabled = false;
    scenario->cameras.resize(1);
    scenario->depth.clear();
    fs::remove_all(base_);
    auto stats = sim::writeSimDataset(*scenario, base_);
    ASSERT_TRUE(stats.ok()) << stats.status().message();
  }

  std::string base_;  // the clean dataset of this test

  /// A copy of the base dataset: files hard-linked (cheap), so a file must be removed before
  /// it is rewritten.
  std::string copyOf(const std::string& name) const {
    const std::string dir = base_ + "_" + name;
    fs::remove_all(dir);
    fs::create_directories(dir);
    for (const auto& e : fs::recursive_directory_iterator(base_)) {
      const fs::path to = dir / fs::relative(e.path(), base_);
      if (e.is_directory()) {
        fs::create_directories(to);
      } else {
        fs::create_hard_link(e.path(), to);
      }
    }
    return dir;
  }

  static std::vector<std::string> readLines(const std::string& path) {
    std::ifstream in(path);
    std::vector<std::string> lines;
    for (std::string l; std::getline(in, l);) lines.push_back(l);
    return lines;
  }
  static void writeLines(const std::string& path, const std::vector<std::string>& lines) {
    fs::remove(path);
    std::ofstream out(path);
    for (const auto& l : lines) out << l << '\n';
  }
  static Timestamp stampOf(const std::string& row) { return std::stoll(row.substr(0, row.find(','))); }

  static DatasetRunResult run(const std::string& dir, const EstimatorOptions& opt = {}) {
    auto reader = openEuroc(dir + "/mav0");
    EXPECT_TRUE(reader.ok()) << reader.status().message();
    auto r = runEstimatorOnDataset(*reader, opt);
    EXPECT_TRUE(r.ok()) << r.status().message();
    for (const auto& e : r->events) std::printf("event %s\n", e.c_str());
    return *r;
  }

  /// 4-DOF ATE (H.3.2) of the keyframes of one tracking segment (-1: all).
  double ate(const DatasetRunResult& r, int segment = -1) const {
    auto gt = io::readEurocGroundTruth(base_ + "/mav0/state_groundtruth_estimate0/data.csv");
    EXPECT_TRUE(gt.ok()) << gt.status().message();
    Trajectory est;
    for (size_t i = 0; i < r.keyframes.size(); ++i) {
      if (segment < 0 || r.keyframe_segments[i] == segment) est.push_back(r.keyframes[i]);
    }
    eval::EvalOptions eo;
    eo.alignment.method = "4dof";
    auto ev = eval::evaluateTrajectory(est, *gt, nullptr, eo);
    EXPECT_TRUE(ev.ok()) << ev.status().message();
    return ev.ok() ? ev->ate.translation.rmse : 1e9;
  }

  static bool hasEvent(const DatasetRunResult& r, const std::string& a, const std::string& b = "") {
    return std::any_of(r.events.begin(), r.events.end(), [&](const std::string& e) {
      return e.find(a) != std::string::npos && e.find(b) != std::string::npos;
    });
  }
};

// A truncated PNG, a deleted PNG and a camera row stamped earlier than the one before it: each
// frame is skipped with a message that names its file, and tracking goes on without a reset.
TEST_F(BadInput, CorruptMissingAndOutOfOrderImages) {
  const std::string dir = copyOf("images");
  const std::string csv = dir + "/mav0/cam0/data.csv";
  std::vector<std::string> rows = readLines(csv);
  ASSERT_GT(rows.size(), 150u);
  auto rowAt = [&](double t_s) {
    for (size_t i = 1; i < rows.size(); ++i) {
      if (stampOf(rows[i]) >= kT0 + static_cast<Timestamp>(t_s * 1e9)) return i;
    }
    return rows.size() - 1;
  };
  // Truncated image at 6.0 s: the first 200 bytes of a PNG.
  const std::string corrupt_name = rows[rowAt(6.0)].substr(rows[rowAt(6.0)].find(',') + 1);
  const std::string corrupt = dir + "/mav0/cam0/data/" + corrupt_name;
  std::string bytes;
  {
    std::ifstream in(corrupt, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  ASSERT_GT(bytes.size(), 1000u);
  fs::remove(corrupt);
  std::ofstream(corrupt, std::ios::binary).write(bytes.data(), 200);
  // Missing image at 6.5 s.
  const std::string missing_name = rows[rowAt(6.5)].substr(rows[rowAt(6.5)].find(',') + 1);
  fs::remove(dir + "/mav0/cam0/data/" + missing_name);
  // The row at 7.0 s stamped 30 ms before the row above it.
  const size_t k = rowAt(7.0);
  const Timestamp early = stampOf(rows[k - 1]) - 30'000'000;
  const std::string early_name = rows[k].substr(rows[k].find(',') + 1);
  rows[k] = std::to_string(early) + "," + early_name;
  writeLines(csv, rows);

  const DatasetRunResult r = run(dir);
  const int frames = static_cast<int>(rows.size()) - 1;
  EXPECT_EQ(r.images, frames - 2);  // the missing and the out-of-order rows never reach the estimator
  EXPECT_EQ(r.input_errors, 1);     // the truncated image
  EXPECT_TRUE(hasEvent(r, corrupt_name, "cannot be decoded"));
  EXPECT_TRUE(hasEvent(r, missing_name, "does not exist"));
  EXPECT_TRUE(hasEvent(r, std::to_string(early), "earlier than"));
  // None of the faults interrupts tracking: the segment that is open at the first one (6 s)
  // runs to the end of the data.
  ASSERT_FALSE(r.segments.empty());
  const TrackingSegment& last = r.segments.back();
  EXPECT_LT(last.t_begin_ns, kT0 + 5'900'000'000);
  EXPECT_GT(last.t_end_ns, kT0 + 9'500'000'000);
  EXPECT_TRUE(last.end_reason.empty()) << last.end_reason;
  EXPECT_EQ(r.final_status, EstimatorStatus::kTracking);
  const double e = ate(r, last.index);
  std::printf("image faults: %d keyframes in the segment across the faults, ATE %.4f m\n", last.keyframes, e);
  EXPECT_GT(last.keyframes, 40);
  EXPECT_LT(e, 0.10);
}

// A 0.5 s hole in the IMU stream. By default (max_imu_gap_s 1 s) it is bridged: one event, no
// reset, an accurate trajectory. With max_imu_gap_s below the hole the estimator resets, starts
// a second tracking segment after the gap, and publishes nothing inside it.
TEST_F(BadInput, ImuGapIsBridgedOrResets) {
  const std::string dir = copyOf("imu_gap");
  const std::string csv = dir + "/mav0/imu0/data.csv";
  std::vector<std::string> rows = readLines(csv), kept;
  const Timestamp gap_begin = kT0 + 6'000'000'000, gap_end = kT0 + 6'500'000'000;
  for (size_t i = 0; i < rows.size(); ++i) {
    const bool in_gap = i > 0 && stampOf(rows[i]) > gap_begin && stampOf(rows[i]) < gap_end;
    if (!in_gap) kept.push_back(rows[i]);
  }
  ASSERT_EQ(rows.size() - kept.size(), 99u);  // 200 Hz: the 99 samples strictly inside
  writeLines(csv, kept);

  const DatasetRunResult bridged = run(dir);
  EXPECT_TRUE(hasEvent(bridged, "IMU gap of 0.500 s", "bridged"));
  ASSERT_FALSE(bridged.segments.empty());
  const TrackingSegment& across = bridged.segments.back();
  EXPECT_LT(across.t_begin_ns, gap_begin - 100'000'000);  // one segment spans the gap
  EXPECT_GT(across.t_end_ns, kT0 + 9'500'000'000);
  EXPECT_EQ(bridged.final_status, EstimatorStatus::kTracking);
  const double e_bridged = ate(bridged, across.index);
  std::printf("IMU gap bridged: %d keyframes in the segment across the gap, ATE %.4f m\n", across.keyframes,
              e_bridged);
  EXPECT_LT(e_bridged, 0.10);

  EstimatorOptions strict;
  strict.max_imu_gap_s = 0.25;
  const DatasetRunResult reset = run(dir, strict);
  EXPECT_TRUE(hasEvent(reset, "reset: IMU gap of 0.500 s", "max_imu_gap_s"));
  ASSERT_EQ(reset.segments.size(), bridged.segments.size() + 1);
  const TrackingSegment& before = reset.segments[reset.segments.size() - 2];
  const TrackingSegment& after = reset.segments.back();
  EXPECT_NE(before.end_reason.find("IMU gap"), std::string::npos) << before.end_reason;
  // No dead reckoning across a gap: the new segment is chained to the last published pose.
  EXPECT_TRUE(hasEvent(reset, "continues the previous frame", "last published pose"));
  EXPECT_LE(before.t_end_ns, gap_begin);
  EXPECT_GT(after.t_begin_ns, gap_end);  // re-initialized after the gap ...
  EXPECT_LT(after.t_begin_ns, gap_end + 2'500'000'000);  // ... soon
  for (const auto& p : reset.keyframes) EXPECT_FALSE(p.t_ns > gap_begin && p.t_ns < gap_end) << p.t_ns;
  EXPECT_EQ(reset.final_status, EstimatorStatus::kTracking);
  const double e0 = ate(reset, before.index), e1 = ate(reset, after.index);
  std::printf("IMU gap reset: %d keyframes before, %d after, ATE %.4f m / %.4f m, re-initialized %.2f s after the gap\n",
              before.keyframes, after.keyframes, e0, e1, toSec(after.t_begin_ns - gap_end));
  EXPECT_LT(e0, 0.10);
  EXPECT_LT(e1, 0.10);
}

}  // namespace
}  // namespace msvio
