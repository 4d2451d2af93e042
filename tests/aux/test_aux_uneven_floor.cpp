// The auxiliary estimator's altitude (4.3.2, 4.45) on a simulated takeoff-hover-land flight over
// an uneven floor — two boxes on it under the forward leg (15 and 30 cm) — with rangefinder
// drop-outs (0.2 s bursts at 0.5 Hz), 3 % spurious short returns, in-flight vibration and
// ground-contact vibration on the IMU (sim/range_sim.h, sim/imu_sim.h): the jump / floor-step
// rejection (aux/range_altitude.h) keeps the height above the takeoff ground within centimetres;
// without it the boxes and the outliers go straight into the altitude. No downward camera: the
// UKF runs on the IMU and the altitude alone.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "msvio/aux/aux_estimator.h"
#include "msvio/sim/imu_sim.h"
#include "msvio/sim/range_sim.h"
#include "msvio/sim/scene.h"
#include "msvio/sim/trajectory.h"

namespace msvio {
namespace {

constexpr double kGroundZ = 0.12;  // body above the floor when landed [m]

struct Flight {
  std::unique_ptr<sim::SimTrajectory> traj;
  std::vector<sim::ImuSimSample> imu;
  std::vector<RangeSample> range;
  std::vector<sim::RangeEvent> events;
  sim::RangeSpec spec;
};

Flight makeFlight(bool uneven, bool faults, uint64_t seed) {
  Flight f;
  auto traj = sim::makeWaypointTrajectory(
      sim::takeoffHoverLandWaypoints(Eigen::Vector3d(0, 0, kGroundZ), 1.0, 2.5, 1.0, 1.0, 0.0), sim::YawMode::kFixed,
      /*tilt=*/true);
  EXPECT_TRUE(traj.ok());
  f.traj = std::move(*traj);
  sim::SceneSpec ss;
  ss.type = "outdoor";
  ss.center = Eigen::Vector3d(0, 0, 1.0);  // floor at z = 0
  ss.size = Eigen::Vector3d(4, 4, 2);
  ss.backdrop_distance = 60.0;
  if (uneven) ss.extra_boxes = {0.30, -0.5, 0.0, 0.50, 0.5, 0.15, 0.80, -0.5, 0.0, 1.30, 0.5, 0.30};
  auto scene = sim::buildScene(ss, seed);
  EXPECT_TRUE(scene.ok()) << scene.status().message();
  sim::ImuSimOptions io;
  io.initial_acc_bias = Eigen::Vector3d(0.03, -0.02, 0.05);
  io.initial_gyro_bias = Eigen::Vector3d(0.001, -0.002, 0.001);
  io.vibration.acc_rms = Eigen::Vector3d::Constant(0.3);
  io.vibration.gyro_rms = Eigen::Vector3d::Constant(0.02);
  io.ground_vibration.acc_rms = Eigen::Vector3d(0.45, 0.6, 0.3);  // the static EuRoC clip's, per sample
  io.ground_vibration.gyro_rms = Eigen::Vector3d(0.04, 0.02, 0.02);
  io.ground_vibration.band_low_hz = 10.0;  // the clip's lines: ~70 Hz (accelerometer), 17-19 Hz (gyro)
  io.ground_vibration.band_high_hz = 100.0;
  io.ground_vibration.rotor_freq_hz = 70.0;
  io.ground_contact_z_m = kGroundZ + 1e-4;
  const Timestamp end = static_cast<Timestamp>(f.traj->endTime() * 1e9);
  f.imu = sim::simulateImu(*f.traj, io, 0, end, seed);
  f.spec.rate_hz = 50.0;
  f.spec.noise_std = 0.01;
  f.spec.p_br = Eigen::Vector3d(0.02, 0.0, -0.06);
  if (faults) {
    f.spec.dropout_rate_hz = 0.5;
    f.spec.dropout_duration_s = 0.2;
    f.spec.outlier_fraction = 0.03;
  }
  f.range = sim::simulateRange(*scene, *f.traj, f.spec, end, seed, &f.events);
  return f;
}

struct Result {
  double max_height_error_m = 0.0;  ///< after the filter is ready, over the flight [m]
  AuxStats stats;
};

Result run(const Flight& f, const AuxOptions& options) {
  AuxSensors sensors;
  sensors.T_ir = Pose(Eigen::Quaterniond(sim::rangefinderRotation()), f.spec.p_br);  // IMU = body
  sensors.range_noise_m = f.spec.noise_std;
  AuxEstimator aux(options, sensors);
  Result r;
  size_t j = 0;
  for (const auto& s : f.imu) {
    while (j < f.range.size() && f.range[j].t_ns <= s.meas.t_ns) aux.addRange(f.range[j++]);
    aux.setClamped(toSec(s.meas.t_ns) < 1.0);  // on the ground (the state machine's rest)
    aux.addImu(s.meas);
    if (!aux.ready()) continue;
    const auto st = aux.state();
    // The IMU's height above the takeoff ground (the floor at z = 0).
    r.max_height_error_m = std::max(r.max_height_error_m, std::abs(st->x.p.z() - s.truth.T_wb.p.z()));
  }
  r.stats = aux.stats();
  return r;
}

// 5 seeds. Measured: flat floor, clean range 1.03-1.36 cm; boxes, drop-outs and outliers
// 1.33-4.14 cm (4-6 floor steps: onto and off each box, and a box edge seen twice); without the
// rejection 47-59 cm. Bounds ~1.5x.
TEST(AuxUnevenFloor, RangeRejectionKeepsTheHeightOverBoxesDropoutsAndOutliers) {
  double worst_flat = 0.0, worst_rough = 0.0, least_unrejected = 1e9;
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    const Flight flat = makeFlight(false, false, seed);
    const Flight rough = makeFlight(true, true, seed);
    int dropouts = 0, outliers = 0;
    for (auto e : rough.events) {
      dropouts += e == sim::RangeEvent::kDropout;
      outliers += e == sim::RangeEvent::kOutlier;
    }
    ASSERT_GT(dropouts, 20);
    ASSERT_GT(outliers, 15);
    const Result a = run(flat, AuxOptions());
    const Result b = run(rough, AuxOptions());
    AuxOptions no_rejection;
    no_rejection.altitude.max_jump_m = 100.0;  // every reading accepted as it comes
    no_rejection.altitude.min_gate_m = 100.0;
    const Result c = run(rough, no_rejection);
    std::printf(
        "seed %llu: flat floor, clean range: height error up to %.4f m (jumps rejected %d); boxes + %d drop-out "
        "readings + %d outliers: up to %.4f m (jumps rejected %d, floor steps %d, no return %d); without the "
        "rejection: up to %.4f m\n",
        static_cast<unsigned long long>(seed), a.max_height_error_m, a.stats.range_jumps, dropouts, outliers,
        b.max_height_error_m, b.stats.range_jumps, b.stats.ground_steps, b.stats.range_no_return,
        c.max_height_error_m);
    EXPECT_EQ(a.stats.ground_steps, 0);
    EXPECT_EQ(a.stats.range_jumps, 0);
    EXPECT_GE(b.stats.ground_steps, 4) << "onto and off each box";
    EXPECT_GE(b.stats.range_jumps, outliers / 2);
    EXPECT_GE(b.stats.range_no_return, dropouts);
    worst_flat = std::max(worst_flat, a.max_height_error_m);
    worst_rough = std::max(worst_rough, b.max_height_error_m);
    least_unrejected = std::min(least_unrejected, c.max_height_error_m);
  }
  EXPECT_LT(worst_flat, 0.021);
  EXPECT_LT(worst_rough, 0.062);
  EXPECT_GT(least_unrejected, 0.3) << "the boxes and the outliers reach the altitude without the rejection";
}

}  // namespace
}  // namespace msvio
