// Closed loop: the trail-selection policies (estimator.window.selection, selection/) on a rendered
// room flight with the real front-end at a small budget (30 trails): each keeps tracking without a
// reset, fills its budget, reports it per camera, and stays within 1.5x of the ATE measured when
// the test was written (docs/selection.md has the full budget sweep).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <utility>

#include "msvio/eval/evaluate.h"
#include "msvio/io/euroc_reader.h"
#include "msvio/io/trajectory_io.h"
#include "msvio/pipeline/dataset_runner.h"
#include "msvio/sim/dataset.h"
#include "scoped_test_data.h"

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
  const test::ScopedTestData cleanup(dir);
  auto stats = sim::writeSimDataset(*scenario, dir);
  ASSERT_TRUE(stats.ok()) << stats.status().message();
  auto gt = io::readEurocGroundTruth(dir + "/mav0/state_groundtruth_estimate0/data.csv");
  ASSERT_TRUE(gt.ok()) << gt.status().message();

  struct Case {
    TrailSelectionStrategy strategy;
    double max_ate_m;  // 1.5x the ATE measured for this flight
  };
  // Measured (seed 1, 20 s, budget 30): longest 0.0126 m, information_gain 0.0128 m (0.0175 m before
  // it scored the window's own observations, selection.window_keyframes: 0), random 0.0153 m
  // (the same as scripts/selection_ate.sh gives through the CLI; main before issue 15's speed-up
  // gives the same).
  for (const Case& c : {Case{TrailSelectionStrategy::kLongest, 1.5 * 0.0126},
                        Case{TrailSelectionStrategy::kInformationGain, 1.5 * 0.0128},
                        Case{TrailSelectionStrategy::kRandom, 1.5 * 0.0153}}) {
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

// Two cameras under one budget (thesis 6.4): scenarios/altitude_yaw_change.yaml (seed 1, forward +
// downward, synchronized, the preset config/sim_rig_multicamera.yaml), budget 20: even split and
// information gain each track without a reset within 1.5x of the ATE measured (docs/selection.md
// has the 5-seed sweep), and the information gain uses both cameras, in shares that change.
TEST(SelectionFlight, TwoCamerasEvenSplitAndInformationGainAtBudget20) {
  auto scenario = sim::loadScenario("scenarios/altitude_yaw_change.yaml");
  ASSERT_TRUE(scenario.ok()) << scenario.status().message();
  scenario->opts.seed = 1;
  const std::string dir = std::string(MSVIO_BINARY_DIR) + "/test_data/pipeline_selection_two_cameras";
  std::filesystem::remove_all(dir);
  const test::ScopedTestData cleanup(dir);
  auto stats = sim::writeSimDataset(*scenario, dir);
  ASSERT_TRUE(stats.ok()) << stats.status().message();
  auto gt = io::readEurocGroundTruth(dir + "/mav0/state_groundtruth_estimate0/data.csv");
  ASSERT_TRUE(gt.ok()) << gt.status().message();
  // Measured (seed 1, budget 20): even split 0.0076 m, information gain 0.0078 m (0.0062 m with
  // selection.window_keyframes: 0; 5 seeds in docs/selection.md)
  // (scripts/selection_multicamera_ate.sh).
  for (const auto& [strategy, max_ate_m] : {std::pair{TrailSelectionStrategy::kEvenSplit, 1.5 * 0.0076},
                                            std::pair{TrailSelectionStrategy::kInformationGain, 1.5 * 0.0078}}) {
    SCOPED_TRACE(enumName(strategy));
    EstimatorOptions opt;  // as config/sim_rig_multicamera.yaml, synchronized
    opt.imu.gravity_magnitude = 9.81;
    opt.window.marginalize_only_solved_trails = false;
    opt.multicamera.mode = MultiCameraMode::kSynchronized;
    opt.window.max_features = 20;
    opt.window.selection.strategy = strategy;
    // The information gain also reports each keyframe's features, selected or not (Figs. 6.7-6.8).
    opt.window.selection.record_features = strategy == TrailSelectionStrategy::kInformationGain;
    auto reader = openEuroc(dir + "/mav0");
    ASSERT_TRUE(reader.ok()) << reader.status().message();
    ASSERT_EQ(reader->cameras().size(), 2u);
    auto run = runEstimatorOnDataset(*reader, opt);
    ASSERT_TRUE(run.ok()) << run.status().message();
    eval::EvalOptions eo;
    eo.alignment.method = "4dof";
    auto ev = eval::evaluateTrajectory(run->keyframes, *gt, nullptr, eo);
    ASSERT_TRUE(ev.ok()) << ev.status().message();
    int optimized = 0, mostly_down = 0, mostly_forward = 0, recorded = 0;
    for (const KeyframeTiming& t : run->timings) {
      if (t.features == 0) continue;
      ++optimized;
      EXPECT_LE(t.features, 20);
      ASSERT_EQ(t.features_per_camera.size(), 2u);
      if (!opt.window.selection.record_features) {
        EXPECT_TRUE(t.selection.empty());
      } else if (!t.selection.empty()) {
        // Selected features of the keyframe images: trails of the optimization seen in this keyframe,
        // so at most the camera's count; both cameras' images are listed, in camera order.
        int selected[2] = {0, 0}, listed[2] = {0, 0};
        int last_cam = 0;
        for (const SelectionFeature& f : t.selection) {
          ASSERT_TRUE(f.cam_id == 0 || f.cam_id == 1);
          EXPECT_GE(f.cam_id, last_cam);
          last_cam = f.cam_id;
          ++listed[f.cam_id];
          selected[f.cam_id] += f.selected ? 1 : 0;
          EXPECT_TRUE(f.px.x() >= -1.0 && f.px.x() <= 753.0 && f.px.y() >= -1.0 && f.px.y() <= 481.0);
        }
        for (int c = 0; c < 2; ++c) EXPECT_LE(selected[c], t.features_per_camera[static_cast<size_t>(c)]);
        EXPECT_GT(listed[0], 0);
        EXPECT_GT(listed[1], 0);
        recorded += selected[0] + selected[1] > 0 && selected[0] + selected[1] < listed[0] + listed[1] ? 1 : 0;
      }
      mostly_forward += t.features_per_camera[0] >= 14 ? 1 : 0;
      mostly_down += t.features_per_camera[1] >= 14 ? 1 : 0;
    }
    std::printf("two cameras, %s: keyframes %zu, resets %d, ATE %.4f m; optimizations %d, >= 14 of 20 forward %d, "
                "downward %d\n",
                enumName(strategy), run->keyframes.size(), run->resets, ev->ate.translation.rmse, optimized,
                mostly_forward, mostly_down);
    EXPECT_EQ(run->resets, 0);
    EXPECT_GT(run->keyframes.size(), 150u);
    EXPECT_LT(ev->ate.translation.rmse, max_ate_m);
    if (strategy == TrailSelectionStrategy::kInformationGain) {
      EXPECT_GT(mostly_forward, 0);  // the allocation follows the flight
      EXPECT_GT(mostly_down, 0);
      EXPECT_GT(recorded, 0.9 * optimized);  // keyframes with both selected and ignored features
    }
  }
}

// The second changing-camera flight (scenarios/facade_descent.yaml, seed 1, budget 10): up at the
// facade the information gain gives the forward camera (1.5 m from the facade) nearly the whole
// budget while even split spends half on the ground 14 m below, and the pose objective
// (information_states: pose) gives the ground about a third; all track without a reset within
// 1.5x of the ATE measured (docs/selection.md has the 5-seed sweep).
TEST(SelectionFlight, FacadeDescentTheForwardCameraTakesTheBudgetAtTheFacade) {
  auto scenario = sim::loadScenario("scenarios/facade_descent.yaml");
  ASSERT_TRUE(scenario.ok()) << scenario.status().message();
  scenario->opts.seed = 1;
  const std::string dir = std::string(MSVIO_BINARY_DIR) + "/test_data/pipeline_selection_facade";
  std::filesystem::remove_all(dir);
  auto stats = sim::writeSimDataset(*scenario, dir);
  ASSERT_TRUE(stats.ok()) << stats.status().message();
  auto gt = io::readEurocGroundTruth(dir + "/mav0/state_groundtruth_estimate0/data.csv");
  ASSERT_TRUE(gt.ok()) << gt.status().message();
  const Timestamp t_start = gt->poses.front().t_ns;  // flight time 0
  // Measured (seed 1, budget 10): even split 0.0114 m, information gain 0.0103 m (0.0110 m with
  // selection.window_keyframes: 0), information gain with pose states 0.0097 m.
  struct Case {
    TrailSelectionStrategy strategy;
    InformationStates states;
    double max_ate_m;
  };
  for (const Case& c : {Case{TrailSelectionStrategy::kEvenSplit, InformationStates::kPosition, 1.5 * 0.0114},
                        Case{TrailSelectionStrategy::kInformationGain, InformationStates::kPosition, 1.5 * 0.0103},
                        Case{TrailSelectionStrategy::kInformationGain, InformationStates::kPose, 1.5 * 0.0097}}) {
    const TrailSelectionStrategy strategy = c.strategy;
    const double max_ate_m = c.max_ate_m;
    const bool pose = c.states == InformationStates::kPose;
    SCOPED_TRACE(std::string(enumName(strategy)) + (pose ? " pose" : ""));
    EstimatorOptions opt;  // as config/sim_rig_multicamera.yaml, synchronized
    opt.imu.gravity_magnitude = 9.81;
    opt.window.marginalize_only_solved_trails = false;
    opt.multicamera.mode = MultiCameraMode::kSynchronized;
    opt.window.max_features = 10;
    opt.window.selection.strategy = strategy;
    opt.window.selection.information_states = c.states;
    auto reader = openEuroc(dir + "/mav0");
    ASSERT_TRUE(reader.ok()) << reader.status().message();
    auto run = runEstimatorOnDataset(*reader, opt);
    ASSERT_TRUE(run.ok()) << run.status().message();
    eval::EvalOptions eo;
    eo.alignment.method = "4dof";
    auto ev = eval::evaluateTrajectory(run->keyframes, *gt, nullptr, eo);
    ASSERT_TRUE(ev.ok()) << ev.status().message();
    double forward = 0.0, total = 0.0;
    for (const KeyframeTiming& t : run->timings) {
      if (t.features == 0 || toSec(t.t_ns - t_start) >= 11.0) continue;
      ASSERT_EQ(t.features_per_camera.size(), 2u);
      forward += t.features_per_camera[0];
      total += t.features;
    }
    ASSERT_GT(total, 0.0);
    std::printf("facade, %s%s: keyframes %zu, resets %d, ATE %.4f m, forward share at the facade %.3f\n",
                enumName(strategy), pose ? " (pose)" : "", run->keyframes.size(), run->resets,
                ev->ate.translation.rmse, forward / total);
    EXPECT_EQ(run->resets, 0);
    EXPECT_GT(run->keyframes.size(), 200u);
    EXPECT_LT(ev->ate.translation.rmse, max_ate_m);
    if (pose) {
      // The far ground's trails hold the attitude: the pose objective gives the downward camera
      // part of the budget at the facade (measured downward share 0.431, 0.366 with
      // selection.window_keyframes: 0; bound 1.5x of the latter: ≥ 0.244).
      EXPECT_LE(forward / total, 1.0 - 0.366 / 1.5);
    } else if (strategy == TrailSelectionStrategy::kInformationGain) {
      EXPECT_GE(forward / total, 0.9);
    } else {
      EXPECT_LE(forward / total, 0.6);
    }
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace msvio
