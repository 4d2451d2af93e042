// Closed loop: the trail-selection policies (estimator.window.selection, selection/) on a rendered
// room flight with the real front-end at a small budget (30 trails): each keeps tracking without a
// reset, fills its budget, reports it per camera, and stays within 1.5x of the ATE measured when
// the test was written (docs/selection.md has the full budget sweep).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "msvio/eval/evaluate.h"
#include "msvio/io/euroc_reader.h"
#include "msvio/io/trajectory_io.h"
#include "msvio/pipeline/dataset_runner.h"
#include "msvio/sim/dataset.h"

namespace msvio {
namespace {

TEST(SelectionFlight, PoliciesAtBudget30OnTheRoomFlight) {
  auto scenario = sim::loadScenario("scenarios/euroc_room.yaml");
  ASSERT_TRUE(scenario.ok()) << scenario.status().message();
  scenario->opts.duration_s = 20.0;
  scenario->cameras.resize(1);
  scenario->depth.clear();
  const std::string dir = std::string(MSVIO_BINARY_DIR) + "/test_data/pipeline_selection_room";
  std::filesystem::remove_all(dir);
  auto stats = sim::writeSimDataset(*scenario, dir);
  ASSERT_TRUE(stats.ok()) << stats.status().message();
  auto gt = io::readEurocGroundTruth(dir + "/mav0/state_groundtruth_estimate0/data.csv");
  ASSERT_TRUE(gt.ok()) << gt.status().message();

  struct Case {
    TrailSelectionStrategy strategy;
    double max_ate_m;  // 1.5x the ATE measured for this flight
  };
  // Measured (seed 1, 20 s, budget 30): longest 0.0123 m, information_gain 0.0142 m, random 0.0157 m
  // (the same as scripts/selection_ate.sh gives through the CLI).
  for (const Case& c : {Case{TrailSelectionStrategy::kLongest, 1.5 * 0.0123},
                        Case{TrailSelectionStrategy::kInformationGain, 1.5 * 0.0142},
                        Case{TrailSelectionStrategy::kRandom, 1.5 * 0.0157}}) {
    SCOPED_TRACE(enumName(c.strategy));
    EstimatorOptions opt;
    opt.window.max_features = 30;
    opt.window.selection.strategy = c.strategy;
    auto reader = openEuroc(dir + "/mav0");
    ASSERT_TRUE(reader.ok()) << reader.status().message();
    auto run = runEstimatorOnDataset(*reader, opt);
    ASSERT_TRUE(run.ok()) << run.status().message();
    ASSERT_GT(run->keyframes.size(), 150u);
    eval::EvalOptions eo;
    eo.alignment.method = "4dof";
    auto ev = eval::evaluateTrajectory(run->keyframes, *gt, nullptr, eo);
    ASSERT_TRUE(ev.ok()) << ev.status().message();
    int full = 0, optimized = 0;
    for (const KeyframeTiming& t : run->timings) {
      if (t.features == 0) continue;
      ++optimized;
      EXPECT_LE(t.features, 30);
      ASSERT_EQ(t.features_per_camera.size(), 1u);
      EXPECT_EQ(t.features_per_camera[0], t.features);
      full += t.features == 30 ? 1 : 0;
    }
    std::printf(
        "%s: keyframes %zu, resets %d, ATE %.4f m, rot %.3f deg, %d of %d optimizations at the budget\n",
        enumName(c.strategy), run->keyframes.size(), run->resets, ev->ate.translation.rmse,
        ev->ate.rotation.rmse, full, optimized);
    EXPECT_EQ(run->resets, 0);
    EXPECT_GT(full, 0.9 * optimized);
    EXPECT_LT(ev->ate.translation.rmse, c.max_ate_m);
  }
}

}  // namespace
}  // namespace msvio
