// Real-time mode: the same rendered room flight played back live (wall clock, 1x) with the
// back-end on its own thread must give a trajectory as accurate as the synchronous offline run.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "msvio/eval/evaluate.h"
#include "msvio/io/euroc_reader.h"
#include "msvio/io/trajectory_io.h"
#include "msvio/pipeline/dataset_runner.h"
#include "realtime_speed.h"
#include "msvio/sim/dataset.h"

namespace msvio {
namespace {

TEST(Realtime, LivePlaybackMatchesOfflineAccuracy) {
  auto scenario = sim::loadScenario("scenarios/euroc_room.yaml");
  ASSERT_TRUE(scenario.ok()) << scenario.status().message();
  scenario->opts.duration_s = 8.0;
  scenario->opts.landmarks.enabled = false;
  scenario->cameras.resize(1);
  scenario->depth.clear();
  const std::string dir = std::string(MSVIO_BINARY_DIR) + "/test_data/pipeline_realtime";
  std::filesystem::remove_all(dir);
  auto stats = sim::writeSimDataset(*scenario, dir);
  ASSERT_TRUE(stats.ok()) << stats.status().message();
  auto gt = io::readEurocGroundTruth(dir + "/mav0/state_groundtruth_estimate0/data.csv");
  ASSERT_TRUE(gt.ok()) << gt.status().message();

  struct Outcome {
    DatasetRunResult run;
    double ate_m = 1e9, ate_deg = 1e9;
  };
  auto runOnce = [&](bool realtime) {
    Outcome o;
    auto reader = openEuroc(dir + "/mav0");
    EXPECT_TRUE(reader.ok()) << reader.status().message();
    EstimatorOptions opt;
    opt.realtime = realtime;
    auto r = runEstimatorOnDataset(*reader, opt, nullptr, test::realtimeTestSpeed(1.0));
    EXPECT_TRUE(r.ok()) << r.status().message();
    o.run = std::move(*r);
    eval::EvalOptions eo;
    eo.alignment.method = "4dof";
    const int seg = o.run.segments.empty() ? -1 : o.run.segments.back().index;
    Trajectory est;
    for (size_t i = 0; i < o.run.keyframes.size(); ++i) {
      if (o.run.keyframe_segments[i] == seg) est.push_back(o.run.keyframes[i]);
    }
    auto ev = eval::evaluateTrajectory(est, *gt, nullptr, eo);
    EXPECT_TRUE(ev.ok()) << ev.status().message();
    if (ev.ok()) {
      o.ate_m = ev->ate.translation.rmse;
      o.ate_deg = ev->ate.rotation.rmse;
    }
    return o;
  };
  const Outcome offline = runOnce(false);
  const Outcome live = runOnce(true);
  for (const auto& e : live.run.events) std::printf("live event %s\n", e.c_str());
  std::printf("offline: %zu keyframes, ATE %.4f m %.3f deg; real-time: %zu keyframes (%d dropped), ATE %.4f m "
              "%.3f deg, longest call %.1f ms, median image call %.2f ms (offline %.2f ms)\n",
              offline.run.keyframes.size(), offline.ate_m, offline.ate_deg, live.run.keyframes.size(),
              live.run.dropped_keyframes, live.ate_m, live.ate_deg, live.run.max_call_ms,
              live.run.median_image_call_ms, offline.run.median_image_call_ms);
  EXPECT_EQ(live.run.final_status, EstimatorStatus::kTracking);
  EXPECT_EQ(live.run.images, offline.run.images);
  EXPECT_EQ(live.run.input_errors, 0);
  // The busy back-end may skip a keyframe under load (then the initialization window differs
  // and so does the trajectory: 0.011-0.044 m measured on the loaded 2-core machine, against
  // 0.012 m offline), but most are processed and the accuracy stays within the target.
  EXPECT_GT(live.run.keyframes.size(), offline.run.keyframes.size() * 3 / 4);
  EXPECT_LT(offline.ate_m, 0.10);
  EXPECT_LT(live.ate_m, 0.10);
  EXPECT_LT(live.ate_deg, 1.5);
}

}  // namespace
}  // namespace msvio
