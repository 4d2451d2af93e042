// The auxiliary estimator and the odometry state machine on a rendered takeoff-hover-land flight
// (scenarios/takeoff_hover_land.yaml: downward camera, downward rangefinder; thesis 4.3-4.4,
// docs/aux.md): odometry from the first IMU sample on the ground, through takeoff (auxiliary),
// the switch to the primary once it is safe, landing (back to the auxiliary, the primary stopped),
// continuous at every switch; accuracy of the final stream against the primary's keyframes.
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
#include "msvio/io/trajectory_io.h"
#include "msvio/io/tum_rgbd_reader.h"
#include "msvio/pipeline/app_config.h"
#include "msvio/pipeline/dataset_runner.h"
#include "msvio/sim/dataset.h"
#include "scoped_test_data.h"

namespace msvio {
namespace {

constexpr Timestamp kT0 = 1'000'000'000;  // the simulator's time origin [ns]

struct Flight {
  DatasetRunResult run;
  std::vector<OdometryOutput> rows;  // the final stream
  io::GroundTruth gt;
  Trajectory final_stream;
};

const Flight& flight() {
  static const Flight f = [] {
    Flight out;
    AppConfig cfg;
    Status s = loadOptionsFile("config/sim_rig.yaml", cfg);
    EXPECT_TRUE(s.ok()) << s.message();
    cfg.dataset.use_range = true;  // the preset leaves the rangefinder out; the auxiliary estimator needs it
    auto scenario = sim::loadScenario("scenarios/takeoff_hover_land.yaml");
    EXPECT_TRUE(scenario.ok()) << scenario.status().message();
    scenario->opts.landmarks.enabled = false;
    // One folder per test: ctest runs each test in its own process, possibly at the same time.
    const std::string dir = std::string(MSVIO_BINARY_DIR) + "/test_data/pipeline_aux_takeoff_" +
                            ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::remove_all(dir);
    const test::ScopedTestData cleanup(dir);  // the run and the ground truth are kept in `out`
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
    for (const auto& o : out.rows) out.final_stream.push_back({o.t_ns, Pose(o.state.q, o.state.p)});
    return out;
  }();
  return f;
}

/// Ground-truth index at t (the simulator writes it at the IMU stamps).
size_t gtIndex(const io::GroundTruth& gt, Timestamp t) {
  auto it = std::lower_bound(gt.poses.begin(), gt.poses.end(), t,
                             [](const StampedPose& p, Timestamp x) { return p.t_ns < x; });
  return std::min<size_t>(static_cast<size_t>(it - gt.poses.begin()), gt.poses.size() - 1);
}

double ate(const Trajectory& est, const io::GroundTruth& gt, double* rot_deg) {
  eval::EvalOptions eo;
  eo.alignment.method = "4dof";
  auto ev = eval::evaluateTrajectory(est, gt, nullptr, eo);
  EXPECT_TRUE(ev.ok()) << ev.status().message();
  if (!ev.ok()) return 1e9;
  *rot_deg = ev->ate.rotation.rmse;
  return ev->ate.translation.rmse;
}

TEST(AuxTakeoff, PublishesFromTheGroundAndSwitchesThroughTheStateMachine) {
  const Flight& f = flight();
  ASSERT_TRUE(f.run.aux);
  ASSERT_FALSE(f.rows.empty());
  // From the first IMU sample after the first range reading (both at t = 0), on every sample.
  EXPECT_LE(f.rows.front().t_ns, kT0 + 10'000'000);
  EXPECT_GE(static_cast<int>(f.rows.size()), f.run.imu_samples - 2);
  for (size_t i = 1; i < f.rows.size(); ++i) ASSERT_EQ(f.rows[i].t_ns - f.rows[i - 1].t_ns, 5'000'000) << i;
  // The state sequence of a takeoff, a flight on the primary, a landing (Fig. 4.7).
  std::vector<OdometryState> states;
  for (const auto& o : f.rows) {
    ASSERT_TRUE(o.odometry_state);
    if (states.empty() || states.back() != *o.odometry_state) states.push_back(*o.odometry_state);
  }
  const std::vector<OdometryState> expected = {OdometryState::kRest, OdometryState::kNonIdeal,
                                               OdometryState::kNominal, OdometryState::kPreRest,
                                               OdometryState::kRest};
  EXPECT_EQ(states, expected);
  for (const auto& o : f.rows) {
    const bool aux = *o.odometry_state == OdometryState::kRest || *o.odometry_state == OdometryState::kNonIdeal;
    EXPECT_EQ(o.source, aux ? OdometrySource::kAux : OdometrySource::kWindow) << o.t_ns;
  }
  EXPECT_EQ(f.run.switch_stats.switches, 2);
  // The primary takes no keyframe at rest: none before takeoff, none after the landing.
  const auto rest_end = std::find_if(f.rows.begin(), f.rows.end(), [](const OdometryOutput& o) {
    return *o.odometry_state != OdometryState::kRest;
  });
  const auto landed = std::find_if(f.rows.rbegin(), f.rows.rend(), [](const OdometryOutput& o) {
    return *o.odometry_state != OdometryState::kRest;
  });
  ASSERT_NE(rest_end, f.rows.end());
  const Timestamp t_takeoff = rest_end->t_ns, t_landed = landed.base()->t_ns;
  for (const auto& k : f.run.keyframes) {
    EXPECT_GT(k.t_ns, t_takeoff);
    EXPECT_LT(k.t_ns, t_landed);
  }
  EXPECT_EQ(f.run.resets, 1);  // the stop at rest (Table 4.1), no failure
}

TEST(AuxTakeoff, ContinuousAtRestAndAtEverySwitch) {
  const Flight& f = flight();
  // On the ground before takeoff (clamped, Table 4.1): position and yaw held.
  double rest_dp = 0.0, rest_dyaw = 0.0, land_dp = 0.0;
  // From the moment the auxiliary UKF is initialized (ready_after_s: its altitude has averaged
  // a few range readings).
  const auto settled = std::find_if(f.rows.begin(), f.rows.end(), [&](const OdometryOutput& o) {
    return o.t_ns >= f.rows.front().t_ns + static_cast<Timestamp>(AuxOptions{}.ready_after_s * 1e9);
  });
  const OdometryOutput& first = *settled;
  const double yaw0 = yawOf(first.state.q.toRotationMatrix());
  // (while the ground truth has not moved: the scenario's first second on the ground)
  const Eigen::Vector3d p_gt0 = f.gt.poses[gtIndex(f.gt, first.t_ns)].pose.p;
  for (auto it = settled; it != f.rows.end(); ++it) {
    const OdometryOutput& o = *it;
    if ((f.gt.poses[gtIndex(f.gt, o.t_ns)].pose.p - p_gt0).norm() > 1e-9) break;
    ASSERT_EQ(*o.odometry_state, OdometryState::kRest);
    rest_dp = std::max(rest_dp, (o.state.p - first.state.p).norm());
    rest_dyaw = std::max(rest_dyaw, std::abs(wrapAngle(yawOf(o.state.q.toRotationMatrix()) - yaw0)));
  }
  // After the landing: the last second (on the ground) stays put.
  const OdometryOutput& last = f.rows.back();
  for (const auto& o : f.rows) {
    if (o.t_ns >= last.t_ns - kNsPerSec / 2) land_dp = std::max(land_dp, (o.state.p - last.state.p).norm());
  }
  // Steps at the switches (against the extrapolated previous row), and the largest step of any
  // other row of the auxiliary source (its own range / velocity corrections), for comparison.
  double aux_step = 0.0;
  Timestamp t_aux_step = 0;
  for (size_t k = 1; k < f.rows.size(); ++k) {
    const OdometryOutput &a = f.rows[k - 1], &b = f.rows[k];
    if (a.source != OdometrySource::kAux || b.source != OdometrySource::kAux) continue;
    const double step = (b.state.p - a.state.p - a.state.v * toSec(b.t_ns - a.t_ns)).norm();
    if (step > aux_step) {
      aux_step = step;
      t_aux_step = b.t_ns;
    }
  }
  const SourceSwitchStats& sw = f.run.switch_stats;
  std::printf("aux takeoff: at rest before takeoff %.3f mm / %.4f deg; last 0.5 s after landing %.3f mm; "
              "switch steps up to %.2e mm / %.2e deg (auxiliary rows' own steps up to %.3f mm, at %.3f s)\n",
              rest_dp * 1e3, rest_dyaw * 180 / M_PI, land_dp * 1e3, sw.max_position_step_m * 1e3,
              sw.max_yaw_step_rad * 180 / M_PI, aux_step * 1e3, toSec(t_aux_step - kT0));
  // Position and yaw held exactly on the ground before takeoff (x, y, yaw clamped; the height
  // held once the filter is ready and still, AuxOptions::hold_height_at_rest; 2.1 mm without
  // it). After the landing the height is held once the altitude slope agrees: measured 0 (1.27 mm
  // without the hold), up to 0.31 mm on 5 other seeds (docs/aux.md). A switch itself adds no step
  // (the new source is aligned onto the output's own motion): rounding only.
  EXPECT_LT(rest_dp, 1e-9);
  EXPECT_LT(rest_dyaw * 180 / M_PI, 1e-9);
  EXPECT_LT(land_dp, 0.0005);
  EXPECT_LT(sw.max_position_step_m, 1e-9);
  EXPECT_LT(sw.max_yaw_step_rad, 1e-9);
}

TEST(AuxTakeoff, AuxiliaryDuringTakeoffAndTheFinalStreamAsAccurateAsThePrimary) {
  const Flight& f = flight();
  // While the auxiliary source is published in the air (non-ideal: takeoff until the primary is
  // safe): body-frame velocity and height against the ground truth.
  double v_err = 0.0, z_err = 0.0;
  int n = 0;
  for (const auto& o : f.rows) {
    if (*o.odometry_state != OdometryState::kNonIdeal) continue;
    const size_t g = gtIndex(f.gt, o.t_ns);
    ASSERT_EQ(f.gt.poses[g].t_ns, o.t_ns);
    const Eigen::Matrix3d R = o.state.q.toRotationMatrix(), Rg = f.gt.poses[g].pose.R();
    v_err = std::max(v_err, (R.transpose() * o.state.v - Rg.transpose() * f.gt.velocity[g]).norm());
    z_err = std::max(z_err, std::abs(o.state.p.z() - f.gt.poses[g].pose.p.z()));
    ++n;
  }
  double rot_final = 0.0, rot_primary = 0.0;
  const double ate_final = ate(f.final_stream, f.gt, &rot_final);
  const double ate_primary = ate(f.run.keyframes, f.gt, &rot_primary);
  std::printf("aux takeoff: %d non-ideal rows: velocity error up to %.4f m/s, height error up to %.4f m; ATE "
              "(4-DOF) final stream %.4f m / %.3f deg over %zu rows, primary keyframes %.4f m / %.3f deg over %zu\n",
              n, v_err, z_err, ate_final, rot_final, f.final_stream.size(), ate_primary, rot_primary,
              f.run.keyframes.size());
  // Measured 0.043 m/s, 9.5 mm; ATE 8.9 mm / 0.317 deg and 8.6 mm (docs/aux.md); bounds ~1.5x.
  EXPECT_GT(n, 100);
  EXPECT_LT(v_err, 0.065);
  EXPECT_LT(z_err, 0.015);
  EXPECT_LT(ate_final, 0.0135);
  EXPECT_LT(rot_final, 0.48);
  EXPECT_LT(ate_primary, 0.013);
}

}  // namespace
}  // namespace msvio
