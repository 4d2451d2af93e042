// The mid-air failure of the primary on a rendered flight (scenarios/failure_forward_down.yaml,
// thesis 4.4, docs/aux.md): the forward camera (the primary's) goes dark for 3 s mid-air while the
// downward camera and the rangefinder keep the auxiliary estimator going. The primary's failure
// detection switches the output to the auxiliary odometry within one keyframe; the published
// position error grows by centimetres over the outage; the primary re-initializes after the light
// returns and the output switches back; no switch adds a step in position or yaw.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "msvio/core/so3.h"
#include "msvio/eval/evaluate.h"
#include "msvio/io/config.h"
#include "msvio/io/euroc_reader.h"
#include "msvio/io/tum_rgbd_reader.h"
#include "msvio/pipeline/app_config.h"
#include "msvio/pipeline/dataset_runner.h"
#include "msvio/sim/dataset.h"

namespace msvio {
namespace {

constexpr Timestamp kT0 = 1'000'000'000;  // the simulator's time origin [ns]
constexpr double kOff = 8.0, kOn = 11.0;  // the forward camera's blackout (the scenario) [s]

Timestamp at(double t) { return kT0 + static_cast<Timestamp>(std::llround(t * 1e9)); }

struct Flight {
  DatasetRunResult run;
  std::vector<OdometryOutput> rows;  // the final stream
  io::GroundTruth gt;
};

const Flight& flight() {
  static const Flight f = [] {
    Flight out;
    AppConfig cfg;
    Status s = loadOptionsFile("config/sim_rig.yaml", cfg);
    EXPECT_TRUE(s.ok()) << s.message();
    // The primary on the forward camera, the downward camera and the rangefinder for the
    // auxiliary estimator (estimator.aux.flow_camera -1 picks cam1, the one looking down).
    cfg.dataset.cameras = {"cam0", "cam1"};
    cfg.dataset.use_range = true;
    auto scenario = sim::loadScenario("scenarios/failure_forward_down.yaml");
    EXPECT_TRUE(scenario.ok()) << scenario.status().message();
    scenario->opts.landmarks.enabled = false;
    const std::string dir = std::string(MSVIO_BINARY_DIR) + "/test_data/pipeline_aux_failure_" +
                            ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::remove_all(dir);
    auto stats = sim::writeSimDataset(*scenario, dir);
    EXPECT_TRUE(stats.ok()) << stats.status().message();
    auto reader = openDataset(dir, cfg.dataset);
    EXPECT_TRUE(reader.ok()) << reader.status().message();
    DatasetRunSinks sinks;
    sinks.imu_rate = [&out](const OdometryOutput& o) { out.rows.push_back(o); };
    auto run = runEstimatorOnDataset(*reader, cfg.estimator, nullptr, 1.0, sinks);
    EXPECT_TRUE(run.ok()) << run.status().message();
    out.run = std::move(*run);
    for (const auto& e : out.run.events) std::printf("event %s\n", e.c_str());
    auto gt = io::readEurocGroundTruth(dir + "/mav0/state_groundtruth_estimate0/data.csv");
    EXPECT_TRUE(gt.ok()) << gt.status().message();
    out.gt = std::move(*gt);
    std::filesystem::remove_all(dir);
    return out;
  }();
  return f;
}

size_t gtIndex(const io::GroundTruth& gt, Timestamp t) {
  auto it = std::lower_bound(gt.poses.begin(), gt.poses.end(), t,
                             [](const StampedPose& p, Timestamp x) { return p.t_ns < x; });
  return std::min<size_t>(static_cast<size_t>(it - gt.poses.begin()), gt.poses.size() - 1);
}

/// The segment ended by the failure during the blackout (null: none).
const TrackingSegment* failedSegment(const DatasetRunResult& r) {
  for (const auto& s : r.segments) {
    if (s.t_reset_ns > at(kOff) && s.t_reset_ns < at(kOn)) return &s;
  }
  return nullptr;
}

TEST(AuxFailure, SwitchesToTheAuxiliaryWithinOneKeyframeOfTheDetectionAndBack) {
  const Flight& f = flight();
  ASSERT_TRUE(f.run.aux);
  ASSERT_FALSE(f.rows.empty());
  for (size_t i = 1; i < f.rows.size(); ++i) ASSERT_EQ(f.rows[i].t_ns - f.rows[i - 1].t_ns, 5'000'000) << i;
  // Fig. 4.7: takeoff on the auxiliary, the primary, its failure (pre-nonideal for one sample:
  // the auxiliary UKF runs in standby), the auxiliary, the re-initialized primary, landing.
  std::vector<OdometryState> states;
  for (const auto& o : f.rows) {
    ASSERT_TRUE(o.odometry_state);
    if (states.empty() || states.back() != *o.odometry_state) states.push_back(*o.odometry_state);
  }
  using S = OdometryState;
  const std::vector<S> expected = {S::kRest,     S::kNonIdeal, S::kNominal, S::kPreNonIdeal,
                                   S::kNonIdeal, S::kNominal,  S::kPreRest, S::kRest};
  EXPECT_EQ(states, expected);
  EXPECT_EQ(f.run.switch_stats.switches, 4);
  // The failure: detected max_visual_outage_s after the light went out (+ one frame).
  const TrackingSegment* failed = failedSegment(f.run);
  ASSERT_NE(failed, nullptr);
  EXPECT_NE(failed->end_reason.find("features tracked for"), std::string::npos) << failed->end_reason;
  const double outage_limit = EstimatorOptions{}.failure.max_visual_outage_s;
  EXPECT_GT(failed->t_reset_ns, at(kOff + outage_limit));
  EXPECT_LT(failed->t_reset_ns, at(kOff + outage_limit + 0.1));
  // The switch: the first auxiliary row after the detection, within one keyframe interval (the
  // primary's median keyframe spacing before the blackout).
  std::vector<Timestamp> gaps;
  for (size_t k = 1; k < f.run.keyframes.size(); ++k) {
    if (f.run.keyframes[k].t_ns < at(kOff))
      gaps.push_back(f.run.keyframes[k].t_ns - f.run.keyframes[k - 1].t_ns);
  }
  ASSERT_GT(gaps.size(), 10u);
  std::nth_element(gaps.begin(), gaps.begin() + static_cast<long>(gaps.size() / 2), gaps.end());
  const Timestamp kf_dt = gaps[gaps.size() / 2];
  const auto sw = std::find_if(f.rows.begin(), f.rows.end(), [&](const OdometryOutput& o) {
    return o.t_ns >= failed->t_reset_ns && o.source == OdometrySource::kAux;
  });
  ASSERT_NE(sw, f.rows.end());
  std::printf(
      "aux failure: detected %.3f s after the light went out, switched %.1f ms later (keyframe interval "
      "%.1f ms)\n",
      toSec(failed->t_reset_ns - at(kOff)), toSec(sw->t_ns - failed->t_reset_ns) * 1e3, toSec(kf_dt) * 1e3);
  EXPECT_LE(sw->t_ns - failed->t_reset_ns, kf_dt);  // measured 10 ms of 100 ms
  // Every row between the failure and the re-initialization is the auxiliary's.
  const TrackingSegment& after = f.run.segments.back();
  ASSERT_GT(after.index, failed->index);
  EXPECT_GT(after.t_begin_ns, at(kOn));
  EXPECT_LT(after.t_begin_ns, at(kOn + 1.5));  // measured 0.9 s after the light returned
  for (const auto& o : f.rows) {
    if (o.t_ns > sw->t_ns && o.t_ns < after.t_begin_ns) {
      ASSERT_EQ(o.source, OdometrySource::kAux) << o.t_ns;
    }
  }
  // Back on the primary after the re-initialization, with no step in position or yaw (the
  // switches are aligned onto the output's own motion, 4.4.2): rounding only.
  EXPECT_TRUE(std::any_of(f.rows.begin(), f.rows.end(), [&](const OdometryOutput& o) {
    return o.t_ns > after.t_begin_ns && o.t_ns < after.t_begin_ns + kNsPerSec &&
           o.source == OdometrySource::kWindow;
  }));
  EXPECT_LT(f.run.switch_stats.max_position_step_m, 1e-9);
  EXPECT_LT(f.run.switch_stats.max_yaw_step_rad, 1e-9);
}

TEST(AuxFailure, PositionErrorGrowsByCentimetresOverTheOutage) {
  const Flight& f = flight();
  // The output's displacement since the light went out against the ground truth's, turned by
  // the output's yaw offset then (a constant frame offset does not count): the error the outage
  // adds, through the primary's IMU coasting until the detection and the auxiliary after it.
  const auto r0 =
      std::find_if(f.rows.begin(), f.rows.end(), [](const OdometryOutput& o) { return o.t_ns >= at(kOff); });
  ASSERT_NE(r0, f.rows.end());
  const size_t g0 = gtIndex(f.gt, r0->t_ns);
  ASSERT_EQ(f.gt.poses[g0].t_ns, r0->t_ns);
  const double dyaw = yawOf(r0->state.q.toRotationMatrix()) - yawOf(f.gt.poses[g0].pose.R());
  const Eigen::Matrix3d Rz = rotZ(dyaw);
  double grow = 0.0, grow_end = 0.0, v_err = 0.0, z_err = 0.0;
  int aux_rows = 0;
  for (auto it = r0; it != f.rows.end() && it->t_ns <= at(kOn); ++it) {
    const size_t g = gtIndex(f.gt, it->t_ns);
    ASSERT_EQ(f.gt.poses[g].t_ns, it->t_ns);
    const Eigen::Vector3d e =
        (it->state.p - r0->state.p) - Rz * (f.gt.poses[g].pose.p - f.gt.poses[g0].pose.p);
    grow = std::max(grow, e.norm());
    grow_end = e.norm();
    if (it->source != OdometrySource::kAux) continue;
    ++aux_rows;
    const Eigen::Matrix3d R = it->state.q.toRotationMatrix(), Rg = f.gt.poses[g].pose.R();
    v_err = std::max(v_err, (R.transpose() * it->state.v - Rg.transpose() * f.gt.velocity[g]).norm());
    z_err = std::max(z_err, std::abs((it->state.p.z() - r0->state.p.z()) -
                                     (f.gt.poses[g].pose.p.z() - f.gt.poses[g0].pose.p.z())));
  }
  std::printf(
      "aux failure: position error growth over the 3 s outage up to %.4f m (%.4f m when the light "
      "returned); %d auxiliary rows in it: body-frame velocity error up to %.4f m/s, height change "
      "error up to %.4f m\n",
      grow, grow_end, aux_rows, v_err, z_err);
  // Measured (seed 3) 41.2 mm (37.5 mm at the light's return), 289 rows, 0.027 m/s, 18.5 mm
  // (docs/aux.md; 5 seeds: scripts/eval_aux_failure.py). The bound is 10 cm; these ~1.5x.
  EXPECT_GT(aux_rows, 200);
  EXPECT_LT(grow, 0.062);
  EXPECT_LT(v_err, 0.041);
  EXPECT_LT(z_err, 0.028);
}

}  // namespace
}  // namespace msvio
