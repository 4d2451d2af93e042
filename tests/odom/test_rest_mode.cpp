// The range-less rest mode (OdometryManager::enableRestMode, aux/stillness.h; docs/aux.md, "Rest
// without a rangefinder"):
//  - the real static EuRoC clip's IMU (motors spinning up on the ground): every sample published
//    from the first, all at rest, the pose held;
//  - a simulated slow sway after 1 s at rest: the rest ends within the detection latency and is
//    never claimed again while the vehicle moves (a false rest would hold a moving vehicle still);
//  - white noise at the configured density: no false motion;
//  - the hand-over to the primary when the motion starts: position and yaw continuous (4.4.2),
//    roll and pitch too (the held rows take the primary's while it tracks);
//  - rest again after the motion: held from the last row, no step.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "msvio/aux/stillness.h"
#include "msvio/core/so3.h"
#include "msvio/odom/odometry_manager.h"
#include "msvio/sim/imu_sim.h"
#include "msvio/sim/recorded_imu.h"
#include "msvio/sim/trajectory.h"

namespace msvio {
namespace {

const char* const kStaticImu = "../shared/data/euroc_v101_static/mav0/imu0/data.csv";

/// config/euroc_mono.yaml's in-flight noise of the EuRoC ADIS16448.
ImuOptions eurocImu() {
  ImuOptions o;
  o.acc_noise_density = 0.0151;
  o.gyro_noise_density = 0.000954;
  o.acc_random_walk = 0.0243;
  o.gyro_random_walk = 0.00069;
  o.gravity_magnitude = 9.81;
  return o;
}

/// The simulator's IMU noise (the ADIS16448 datasheet values, sim/imu_sim.h).
ImuOptions simImu() {
  ImuOptions o;
  const sim::ImuSimOptions s;
  o.acc_noise_density = s.acc_noise_density;
  o.gyro_noise_density = s.gyro_noise_density;
  o.acc_random_walk = s.acc_random_walk;
  o.gyro_random_walk = s.gyro_random_walk;
  o.gravity_magnitude = 9.81;
  return o;
}

struct RestRun {
  OdometryManager odom;
  std::vector<OdometryOutput> rows;
  std::vector<std::string> events;
  explicit RestRun(const ImuOptions& imu) : odom(OdometryOptions(), imu, Pose(), /*imu_is_body=*/true) {
    RestModeOptions ro;
    ro.enabled = true;
    const AuxOptions ao;
    odom.enableRestMode(ro, ao);
    odom.setImuRateCallback([this](const OdometryOutput& o) { rows.push_back(o); });
    odom.setEventSink([this](Timestamp, const std::string& e) { events.push_back(e); });
  }
  void feed(const ImuSample& s, EstimatorStatus st = EstimatorStatus::kWaitingForMotion) {
    const bool propagated = odom.propagate(s);
    odom.publishImuRate(s, propagated, st);
  }
};

double maxDistanceFromFirst(const std::vector<OdometryOutput>& rows) {
  double d = 0.0;
  for (const auto& r : rows) d = std::max(d, (r.state.p - rows.front().state.p).norm());
  return d;
}

TEST(RestMode, RealStaticEurocClipIsHeldFromTheFirstSample) {
  auto imu = sim::readImuCsv(kStaticImu);
  ASSERT_TRUE(imu.ok()) << imu.status().message();
  ASSERT_EQ(imu->size(), 971u);
  RestRun run(eurocImu());
  for (const ImuSample& s : *imu) run.feed(s);
  ASSERT_EQ(run.rows.size(), imu->size()) << "a row for every IMU sample, from the first";
  EXPECT_EQ(run.rows.front().t_ns, imu->front().t_ns);
  double max_yaw = 0.0, max_speed = 0.0, max_tilt = 0.0, max_tilt_late = 0.0;
  const double yaw0 = yawOf(run.rows.front().state.q.toRotationMatrix());
  const Eigen::Vector3d up_last = run.rows.back().state.q.conjugate() * Eigen::Vector3d::UnitZ();
  for (const auto& r : run.rows) {
    // The tilt: world up in the body frame, against the last row's (the rest's settled gravity).
    const Eigen::Vector3d up = r.state.q.conjugate() * Eigen::Vector3d::UnitZ();
    const double tilt = std::acos(std::min(1.0, up.dot(up_last)));
    max_tilt = std::max(max_tilt, tilt);
    if (toSec(r.t_ns - imu->front().t_ns) > 1.0) max_tilt_late = std::max(max_tilt_late, tilt);
    EXPECT_EQ(r.source, OdometrySource::kAux);
    ASSERT_TRUE(r.odometry_state.has_value());
    EXPECT_EQ(*r.odometry_state, OdometryState::kRest) << toSec(r.t_ns - imu->front().t_ns);
    max_yaw = std::max(max_yaw, std::abs(wrapAngle(yawOf(r.state.q.toRotationMatrix()) - yaw0)));
    max_speed = std::max(max_speed, r.state.v.norm());
    ASSERT_EQ(r.covariance.rows(), 9);
    EXPECT_GT(r.covariance.diagonal().minCoeff(), 0.0);
  }
  const double d = maxDistanceFromFirst(run.rows);
  std::printf("static clip: %zu rows at rest, largest distance from the first %.6f m, yaw %.6f deg, tilt from the "
              "last row %.4f deg (after 1 s: %.4f deg)\n",
              run.rows.size(), d, max_yaw * 180.0 / M_PI, max_tilt * 180.0 / M_PI, max_tilt_late * 180.0 / M_PI);
  // Gravity from the rest's reference mean (its first 1 s, then fixed): the held attitude settles
  // within the first second (the complementary filter tilted by 3.1 deg within 0.9 s here).
  EXPECT_LT(max_tilt_late, 1e-9);
  EXPECT_LT(d, 1e-3);  // the bound; held: 0
  EXPECT_LT(max_yaw, 1e-9);
  EXPECT_EQ(max_speed, 0.0);
  // The test's statistics over the clip (for the threshold's margin, docs/aux.md).
  StillnessDetector det(StillnessOptions(), 0.0151, 0.000954, 9.81);
  det.beginRest();
  double worst = 0.0;
  for (const ImuSample& s : *imu) {
    det.add(s);
    const StillnessTest t = det.test();
    worst = std::max({worst, t.z_ref_acc, t.z_ref_gyro, t.z_half_acc, t.z_half_gyro});
  }
  std::printf("static clip: largest stillness statistic %.2f sigma (bound %.1f)\n", worst,
              StillnessOptions().threshold_sigmas);
  EXPECT_LT(worst, StillnessOptions().threshold_sigmas);
}

/// At rest until t_start, then `periods` full periods of a sway along x,
/// x(t) = A (1 − cos(2π f (t − t_start))) / 2, and optionally about yaw, then at rest again.
class Sway final : public sim::SimTrajectory {
 public:
  Sway(double t_start, int periods, double t_end, double amplitude_m, double freq_hz, double yaw_amplitude_rad)
      : t0_(t_start), t_stop_(t_start + periods / freq_hz), t1_(t_end), a_(amplitude_m), f_(freq_hz),
        y_(yaw_amplitude_rad) {}
  double startTime() const override { return 0.0; }
  double endTime() const override { return t1_; }
  bool moving(double t) const { return t > t0_ && t < t_stop_; }
  double stopTime() const { return t_stop_; }
  sim::ChannelDerivs position(double t) const override {
    sim::ChannelDerivs c;
    c.d0 = Eigen::Vector3d(0.0, 0.0, 0.1);
    if (!moving(t)) return c;
    const double w = 2.0 * M_PI * f_, u = w * (t - t0_);
    c.d0.x() = 0.5 * a_ * (1.0 - std::cos(u));
    c.d1.x() = 0.5 * a_ * w * std::sin(u);
    c.d2.x() = 0.5 * a_ * w * w * std::cos(u);
    c.d3.x() = -0.5 * a_ * w * w * w * std::sin(u);
    return c;
  }
  sim::ChannelDerivs euler(double t, const sim::ChannelDerivs&) const override {
    sim::ChannelDerivs c;
    if (!moving(t)) return c;
    const double w = 2.0 * M_PI * f_, u = w * (t - t0_);
    c.d0.z() = 0.5 * y_ * (1.0 - std::cos(u));
    c.d1.z() = 0.5 * y_ * w * std::sin(u);
    c.d2.z() = 0.5 * y_ * w * w * std::cos(u);
    return c;
  }
  /// Speed [m/s] and yaw rate [rad/s] of the truth.
  double speed(double t) const { return std::abs(position(t).d1.x()); }
  double yawRate(double t) const { return std::abs(euler(t, {}).d1.z()); }

 private:
  double t0_, t_stop_, t1_, a_, f_, y_;
};

struct SwayResult {
  double first_motion_s = -1.0;    ///< first row not at rest after the sway began [s]
  int rest_rows_while_moving = 0;  ///< rows at rest after that while speed > 1 cm/s or yaw rate > 0.3 deg/s
  double rest_again_s = -1.0;      ///< first row at rest after the sway stopped [s after the stop]
  double held_error_m = 0.0;       ///< largest distance of a rest row after the sway from its true 0 [m]
  SourceSwitchStats switches;
};

/// The sway through the rest mode, without a primary (the motion then dead-reckoned from the
/// held pose), or with a perfect primary that tracks from the start (keyframes of the truth at
/// 10 Hz): its rows are published while moving, and the rest after the sway is entered again.
SwayResult runSway(const Sway& traj, const ImuOptions& noise, uint64_t seed, double t_start, bool primary) {
  sim::ImuSimOptions so;
  so.initial_acc_bias = Eigen::Vector3d(0.05, -0.03, 0.04);
  so.initial_gyro_bias = Eigen::Vector3d(0.002, -0.001, 0.003);
  const auto imu = sim::simulateImu(traj, so, 0, static_cast<Timestamp>(traj.endTime() * 1e9), seed);
  RestRun run(noise);
  SwayResult r;
  std::vector<ImuSample> seen;
  auto truth = [&](const sim::ImuSimSample& s) {
    NavState x;
    x.t_ns = s.meas.t_ns;
    x.p = s.truth.T_wb.p;
    x.q = s.truth.T_wb.q;
    x.v = s.truth.v_w;
    x.b_a = s.acc_bias;
    x.b_w = s.gyro_bias;
    return x;
  };
  for (size_t k = 0; k < imu.size(); ++k) {
    const auto& s = imu[k];
    seen.push_back(s.meas);
    const bool keyframe = primary && k % 20 == 0;
    if (keyframe) {
      SourceState st;
      st.x = truth(s);
      if (k == 0) {
        run.odom.beginSegment(st, seen);
      } else {
        run.odom.publishKeyframe(st, EstimatorStatus::kTracking);
        run.odom.continueFrom(st.x);
      }
    }
    const size_t before = run.rows.size();
    const bool propagated = run.odom.propagate(s.meas);
    run.odom.publishImuRate(s.meas, propagated, primary ? EstimatorStatus::kTracking : EstimatorStatus::kInitializing);
    if (run.rows.size() == before) continue;  // no row at this sample
    const OdometryOutput& row = run.rows.back();
    const double t = toSec(s.meas.t_ns);
    const bool rest = row.odometry_state == OdometryState::kRest;
    if (traj.moving(t) && !rest && r.first_motion_s < 0.0) r.first_motion_s = t - t_start;
    if (r.first_motion_s >= 0.0 && rest && (traj.speed(t) > 0.01 || traj.yawRate(t) > 0.3 * M_PI / 180.0)) {
      ++r.rest_rows_while_moving;
    }
    if (t > traj.stopTime() && rest) {
      if (r.rest_again_s < 0.0) r.rest_again_s = t - traj.stopTime();
      r.held_error_m = std::max(r.held_error_m, (row.state.p - run.rows.front().state.p).norm());
    }
  }
  r.switches = run.odom.switchStats();
  return r;
}

// A 5 cm sway at 0.25 Hz along x (up to 3.9 cm/s and 0.062 m/s^2; 3 periods) after 1 s at rest,
// no rotation, with the simulator's (datasheet) noise as the configured one: the rest ends within
// 0.36 s of the motion's start (5 seeds, measured), and no row claims rest while the vehicle
// moves faster than 1 cm/s — without a primary (dead reckoning, 1.5 s) and with a perfect one
// (whose rows, after the sway, go back to rest).
TEST(RestMode, NoRestClaimedWhileSwayingSlowly) {
  const double t_start = 1.0;
  const Sway sway(t_start, 3, 16.0, 0.05, 0.25, 0.0);
  for (bool primary : {false, true}) {
    double worst_latency = 0.0;
    for (uint64_t seed = 1; seed <= 5; ++seed) {
      const SwayResult r = runSway(sway, simImu(), seed, t_start, primary);
      std::printf("sway 5 cm / 0.25 Hz, %s, seed %llu: rest left %.3f s after the motion began, rest rows while "
                  "moving %d, rest again %.2f s after the stop (held %.4f m from the start)\n",
                  primary ? "perfect primary" : "no primary", static_cast<unsigned long long>(seed), r.first_motion_s,
                  r.rest_rows_while_moving, r.rest_again_s, r.held_error_m);
      ASSERT_GE(r.first_motion_s, 0.0) << "the motion was never detected";
      worst_latency = std::max(worst_latency, r.first_motion_s);
      EXPECT_EQ(r.rest_rows_while_moving, 0);
      if (primary) {
        EXPECT_GE(r.rest_again_s, 0.0) << "still after the sway, and the primary says so";
        EXPECT_LT(r.rest_again_s, 1.25);  // measured 0.76-0.83 s
        // rest -> primary -> rest: both switches continuous (4.4.2, the rows' own motion taken out).
        EXPECT_EQ(r.switches.switches, 2);
        EXPECT_LT(r.switches.max_position_step_m, 1e-9);
        EXPECT_LT(r.switches.max_yaw_step_rad, 1e-9);
        // The held pose after the sway: the truth's 0 up to the motion lost in the detection
        // latency (the held pose ignores the first millimetres). Measured 1.3-3.8 mm.
        EXPECT_LT(r.held_error_m, 0.006);
      }
    }
    EXPECT_LT(worst_latency, 0.55);
  }
}

// A slow yaw sway only (0.05 rad at 0.25 Hz: up to 2.3 deg/s), no translation.
TEST(RestMode, NoRestClaimedWhileTurningSlowly) {
  const double t_start = 1.0;
  const Sway sway(t_start, 2, 12.0, 0.0, 0.25, 0.05);
  for (bool primary : {false, true}) {
    for (uint64_t seed = 1; seed <= 3; ++seed) {
      const SwayResult r = runSway(sway, simImu(), seed, t_start, primary);
      std::printf("yaw sway, %s, seed %llu: rest left %.3f s after the turn began, rest rows while turning %d, rest "
                  "again %.2f s after the stop\n",
                  primary ? "perfect primary" : "no primary", static_cast<unsigned long long>(seed), r.first_motion_s,
                  r.rest_rows_while_moving, r.rest_again_s);
      ASSERT_GE(r.first_motion_s, 0.0);
      EXPECT_LT(r.first_motion_s, 0.5);
      EXPECT_EQ(r.rest_rows_while_moving, 0);
    }
  }
}

// White noise at exactly the configured density, 60 s: the stillness test never fails.
TEST(RestMode, WhiteNoiseAtTheConfiguredDensityStaysAtRest) {
  const ImuOptions imu = eurocImu();
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  const double sa = imu.acc_noise_density * std::sqrt(200.0), sw = imu.gyro_noise_density * std::sqrt(200.0);
  RestRun run(imu);
  for (int k = 0; k < 12000; ++k) {
    ImuSample s;
    s.t_ns = 1'000'000'000LL + k * 5'000'000LL;
    s.acc = Eigen::Vector3d(0.1, -0.2, 9.79) + sa * Eigen::Vector3d(n(rng), n(rng), n(rng));
    s.gyro = Eigen::Vector3d(0.01, 0.02, -0.01) + sw * Eigen::Vector3d(n(rng), n(rng), n(rng));
    run.feed(s);
  }
  ASSERT_EQ(run.rows.size(), 12000u);
  int moving = 0;
  for (const auto& r : run.rows) moving += r.odometry_state != OdometryState::kRest;
  EXPECT_EQ(moving, 0);
  EXPECT_EQ(maxDistanceFromFirst(run.rows), 0.0);
}

}  // namespace
}  // namespace msvio
