// Failure detection and recovery on rendered flights (real front-end, no oracle), run with the
// simulator-rig preset config/sim_rig.yaml:
//  - lights off (thesis 7.6.1): a short blackout is coasted through on the IMU; a long one is
//    detected as a failure, and the estimator re-initializes once the light is back;
//  - the aggressive-stops square (thesis 5.4.1): hard accelerations and stops, no divergence.
#include <gtest/gtest.h>

#include "msvio/pipeline/app_config.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "msvio/eval/evaluate.h"
#include "msvio/io/config.h"
#include "msvio/io/euroc_reader.h"
#include "msvio/io/tum_rgbd_reader.h"
#include "msvio/io/trajectory_io.h"
#include "msvio/pipeline/dataset_runner.h"
#include "msvio/sim/dataset.h"

namespace msvio {
namespace {

constexpr Timestamp kT0 = 1'000'000'000;  // the simulator's time origin [ns]
Timestamp at(double t_s) { return kT0 + static_cast<Timestamp>(std::llround(t_s * 1e9)); }

// The `msvio` configuration file layout (dataset + estimator sections), as the CLI reads it.
using RunConfig = AppConfig;

struct Flight {
  std::string dir;
  DatasetRunResult run;
  io::GroundTruth gt;
};

Flight simulateAndRun(sim::Scenario scenario, const std::string& name) {
  Flight f;
  RunConfig cfg;
  Status s = loadOptionsFile("config/sim_rig.yaml", cfg);
  EXPECT_TRUE(s.ok()) << s.message();
  scenario.cameras.resize(1);  // the monocular estimator: cam0
  scenario.depth.clear();
  scenario.opts.landmarks.enabled = false;
  f.dir = std::string(MSVIO_BINARY_DIR) + "/test_data/" + name;
  std::filesystem::remove_all(f.dir);
  auto stats = sim::writeSimDataset(scenario, f.dir);
  EXPECT_TRUE(stats.ok()) << stats.status().message();
  auto reader = openDataset(f.dir, cfg.dataset);
  EXPECT_TRUE(reader.ok()) << reader.status().message();
  auto run = runEstimatorOnDataset(*reader, cfg.estimator);
  EXPECT_TRUE(run.ok()) << run.status().message();
  f.run = std::move(*run);
  for (const auto& e : f.run.events) std::printf("event %s\n", e.c_str());
  auto gt = io::readEurocGroundTruth(f.dir + "/mav0/state_groundtruth_estimate0/data.csv");
  EXPECT_TRUE(gt.ok()) << gt.status().message();
  f.gt = std::move(*gt);
  return f;
}

/// 4-DOF ATE (H.3.2) of one tracking segment: translation RMSE [m], max [m], rotation RMSE [deg].
struct SegmentAte {
  double rmse_m = 1e9, max_m = 1e9, rot_deg = 1e9;
  int poses = 0;
};
SegmentAte segmentAte(const Flight& f, int segment) {  // segment -1: the whole run, one alignment
  Trajectory est;
  for (size_t i = 0; i < f.run.keyframes.size(); ++i) {
    if (segment < 0 || f.run.keyframe_segments[i] == segment) est.push_back(f.run.keyframes[i]);
  }
  SegmentAte out;
  out.poses = static_cast<int>(est.size());
  eval::EvalOptions eo;
  eo.alignment.method = "4dof";
  auto ev = eval::evaluateTrajectory(est, f.gt, nullptr, eo);
  EXPECT_TRUE(ev.ok()) << ev.status().message();
  if (ev.ok()) {
    out.rmse_m = ev->ate.translation.rmse;
    out.max_m = ev->ate.translation.max;
    out.rot_deg = ev->ate.rotation.rmse;
  }
  return out;
}

const TrackingSegment* segmentAt(const DatasetRunResult& r, Timestamp t) {
  for (const auto& s : r.segments) {
    if (s.t_begin_ns <= t && t <= s.t_end_ns) return &s;
  }
  return nullptr;
}

// Lights go out twice (brightness factor 0: only the black level and sensor noise remain):
// for 0.7 s at 4.5 s, shorter than max_visual_outage_s, and for 3 s at 7.5 s. The short
// blackout is bridged by the IMU with the IMU-rate output running on; the long one is detected
// (no tracked features for longer than max_visual_outage_s), the estimator resets, publishes
// nothing while blind, and re-initializes after the light returns at 10.5 s.
TEST(FailureRecovery, LightsOffDetectedAndRecovered) {
  auto scenario = sim::loadScenario("scenarios/lights_off.yaml");
  ASSERT_TRUE(scenario.ok()) << scenario.status().message();
  scenario->opts.duration_s = 14.0;
  ASSERT_FALSE(scenario->cameras.empty());
  scenario->cameras[0].render.exposure_schedule = {4.5, 0.0, 5.2, 1.0, 7.5, 0.0, 10.5, 1.0};
  const Flight f = simulateAndRun(*scenario, "pipeline_lights_off");
  const DatasetRunResult& r = f.run;
  const double outage_limit = EstimatorOptions{}.failure.max_visual_outage_s;

  // Short blackout: coasted, one segment across it, IMU-rate output inside it.
  const TrackingSegment* coasted = segmentAt(r, at(4.4));
  ASSERT_NE(coasted, nullptr) << "not tracking before the first blackout";
  EXPECT_GE(coasted->t_end_ns, at(7.4)) << "the 0.7 s blackout interrupted tracking";
  const auto imu_in_short = std::count_if(r.imu_rate.begin(), r.imu_rate.end(), [](const StampedPose& p) {
    return p.t_ns > at(4.6) && p.t_ns < at(5.1);
  });
  EXPECT_GT(imu_in_short, 80);  // 200 Hz over 0.5 s: the output keeps running while coasting

  // Long blackout: the failure is detected within max_visual_outage_s (+ one frame).
  EXPECT_NE(coasted->end_reason.find("features tracked for"), std::string::npos) << coasted->end_reason;
  const Timestamp t_fail = coasted->t_reset_ns;
  EXPECT_GT(t_fail, at(7.5 + outage_limit));
  EXPECT_LT(t_fail, at(7.5 + outage_limit + 0.1));  // within one frame (15 Hz) of the limit
  EXPECT_LE(coasted->t_end_ns, at(7.5));            // no keyframe from the dark frames
  // Nothing is published between the reset and the re-initialization after the light returns.
  const TrackingSegment& after = r.segments.back();
  ASSERT_GT(after.index, coasted->index);
  EXPECT_GT(after.t_begin_ns, at(10.5));
  EXPECT_LT(after.t_begin_ns, at(12.5));  // recovered within 2 s of the light coming back
  for (const auto& p : r.keyframes) EXPECT_FALSE(p.t_ns > at(7.5 + outage_limit) && p.t_ns < at(10.5)) << p.t_ns;
  for (const auto& p : r.imu_rate) EXPECT_FALSE(p.t_ns > at(7.5 + outage_limit + 0.1) && p.t_ns < at(10.5)) << p.t_ns;
  EXPECT_EQ(r.final_status, EstimatorStatus::kTracking);

  const SegmentAte a = segmentAte(f, coasted->index), b = segmentAte(f, after.index), all = segmentAte(f, -1);
  std::printf("lights off: segment %d (%d kf, through the 0.7 s blackout) ATE %.4f m (max %.4f m) %.3f deg; "
              "failure detected %.2f s after the light went out; re-initialized %.2f s after it returned; "
              "segment %d (%d kf) ATE %.4f m %.3f deg; whole run (chained, one alignment) ATE %.4f m (max %.4f m) "
              "%.3f deg\n",
              coasted->index, a.poses, a.rmse_m, a.max_m, a.rot_deg, toSec(t_fail - at(7.5)),
              toSec(after.t_begin_ns - at(10.5)), after.index, b.poses, b.rmse_m, b.rot_deg, all.rmse_m, all.max_m,
              all.rot_deg);
  // Segment chaining (4.4.2): the recovered segment continues the first one's frame through IMU
  // dead reckoning over the ~4 s without vision, so one alignment fits the whole run.
  EXPECT_TRUE(std::any_of(r.events.begin(), r.events.end(), [](const std::string& e) {
    return e.find("continues the previous frame: aligned to the IMU dead-reckoned pose") != std::string::npos;
  }));
  EXPECT_LT(all.rmse_m, 0.10);
  EXPECT_LT(all.rot_deg, 2.0);
  // Keyframes at ~10 Hz from the 15 Hz camera: a keyframe whose IMU sample arrives after the
  // image waits for it instead of being dropped.
  EXPECT_GT(coasted->keyframes, 8.5 * toSec(coasted->t_end_ns - coasted->t_begin_ns));
  EXPECT_LT(a.rmse_m, 0.10);
  EXPECT_LT(a.rot_deg, 2.0);
  // The recovered segment is ~2 s (~1 m) long: its 4-DOF alignment yaw rests on a short, nearly
  // straight path, so its rotation RMSE measures the alignment more than the estimate (on a
  // 17 s version of this flight the same segment, 5 s long, has 1.25 deg). Position only.
  EXPECT_LT(b.rmse_m, 0.10);
}

// The aggressive-stops square: ~3 m/s^2 accelerations into and out of 0.5 s stops with the
// multirotor tilt. The estimator must not diverge: bounded error over the whole flight.
TEST(FailureRecovery, AggressiveStopsSquareDoesNotDiverge) {
  auto scenario = sim::loadScenario("scenarios/mocap_square_stops.yaml");
  ASSERT_TRUE(scenario.ok()) << scenario.status().message();
  scenario->opts.duration_s = 12.0;
  const Flight f = simulateAndRun(*scenario, "pipeline_square_stops");
  const DatasetRunResult& r = f.run;
  ASSERT_FALSE(r.segments.empty());
  const TrackingSegment& last = r.segments.back();
  EXPECT_EQ(r.final_status, EstimatorStatus::kTracking);
  EXPECT_GT(last.t_end_ns, at(11.5));
  int tracked_kf = 0;
  for (const auto& s : r.segments) tracked_kf += s.keyframes;
  for (const auto& s : r.segments) {
    const SegmentAte a = segmentAte(f, s.index);
    std::printf("square stops: segment %d %.2f-%.2f s, %d kf, ATE %.4f m (max %.4f m) %.3f deg%s%s\n", s.index,
                toSec(s.t_begin_ns - kT0), toSec(s.t_end_ns - kT0), s.keyframes, a.rmse_m, a.max_m, a.rot_deg,
                s.end_reason.empty() ? "" : ", ended: ", s.end_reason.c_str());
    EXPECT_LT(a.rmse_m, 0.15);
    EXPECT_LT(a.max_m, 0.40);
  }
  EXPECT_LE(r.resets, 1);
  EXPECT_GT(tracked_kf, 80);  // 10 Hz keyframes over most of the 12 s
}

}  // namespace
}  // namespace msvio
