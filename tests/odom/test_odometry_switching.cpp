// OdometryManager with the auxiliary estimator (odom/odometry_manager.h, thesis 4.4.2): on
// scripted inputs — a climb seen by the rangefinder, a primary that initializes in a frame of its
// own (other origin, yaw 1 rad) and later fails — the final stream switches auxiliary → primary
// → auxiliary with position and yaw continuous and the velocity turned by the switch's yaw.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "msvio/core/so3.h"
#include "msvio/odom/odometry_manager.h"

namespace msvio {
namespace {

constexpr Timestamp kDt = 5'000'000;  // 200 Hz

struct Script {
  ImuOptions imu;
  OdometryManager odom;
  std::vector<OdometryOutput> rows;
  std::vector<std::string> events;
  std::vector<ImuSample> samples;
  Timestamp t = 0;
  double range = 0.1;
  double climb = 0.0;  // [m/s] of the range
  EstimatorStatus status = EstimatorStatus::kInitializing;
  static ImuOptions gravity() {
    ImuOptions o;
    o.gravity_magnitude = 9.81;
    return o;
  }
  /// standby: AuxiliaryOdometryOptions::standby (the UKF kept running while nominal).
  explicit Script(bool standby = true) : imu(gravity()), odom(OdometryOptions{}, imu, Pose(), true) {
    AuxSensors s;
    s.gravity = 9.81;
    s.T_ir = Pose(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())), Eigen::Vector3d::Zero());
    AuxiliaryOdometryOptions ao;
    ao.standby = standby;
    odom.enableAux(ao, s);
    odom.setImuRateCallback([this](const OdometryOutput& o) { rows.push_back(o); });
    odom.setEventSink([this](Timestamp, const std::string& e) { events.push_back(e); });
  }
  void run(double seconds) {
    for (int k = 0; k < static_cast<int>(std::lround(seconds * 200)); ++k) {
      t += kDt;
      ImuSample s;
      s.t_ns = t;
      s.acc = Eigen::Vector3d(0, 0, 9.81);
      samples.push_back(s);
      const bool propagated = odom.propagate(s);
      if (t % 20'000'000 == 0) {
        range += climb * 0.02;
        odom.addRange(RangeSample{t, range});
      }
      odom.publishImuRate(s, propagated, status);
    }
  }
};

/// Largest step between consecutive rows beyond the previous row's velocity, and largest yaw step.
void steps(const std::vector<OdometryOutput>& rows, size_t from, size_t to, double* dp, double* dyaw) {
  *dp = *dyaw = 0.0;
  for (size_t i = std::max<size_t>(from, 1); i < to; ++i) {
    const NavState &a = rows[i - 1].state, &b = rows[i].state;
    *dp = std::max(*dp, (b.p - a.p - a.v * 0.005).norm());
    *dyaw = std::max(*dyaw, std::abs(wrapAngle(yawOf(b.q.toRotationMatrix()) - yawOf(a.q.toRotationMatrix()))));
  }
}

size_t firstRowOf(const std::vector<OdometryOutput>& rows, size_t from, OdometrySource s) {
  for (size_t i = from; i < rows.size(); ++i) {
    if (rows[i].source == s) return i;
  }
  return rows.size();
}

void switchBothWays(bool standby) {
  Script sc(standby);
  sc.run(1.0);  // on the ground
  ASSERT_FALSE(sc.rows.empty());
  EXPECT_EQ(*sc.rows.back().odometry_state, OdometryState::kRest);
  sc.climb = 0.5;
  sc.run(1.0);  // climb through the takeoff threshold
  EXPECT_EQ(*sc.odom.odometryState(), OdometryState::kNonIdeal);
  sc.climb = 0.0;
  sc.run(0.5);
  // The primary initializes in its own frame: 5 m away, yawed 1 rad, with the body velocity the
  // auxiliary has (so that it is safe).
  const auto xa = sc.odom.auxEstimator()->state();
  ASSERT_TRUE(xa);
  SourceState first;
  first.x.t_ns = sc.t;
  first.x.q = Eigen::Quaterniond(rotZ(1.0));
  first.x.p = Eigen::Vector3d(5.0, -2.0, 7.0);
  first.x.v = first.x.q * (xa->x.q.conjugate() * xa->x.v);
  sc.odom.beginSegment(first, sc.samples);
  sc.odom.publishKeyframe(first, EstimatorStatus::kTracking);
  sc.status = EstimatorStatus::kTracking;
  const size_t before = sc.rows.size();
  sc.run(1.0);
  EXPECT_EQ(*sc.odom.odometryState(), OdometryState::kNominal);
  const size_t sw1 = firstRowOf(sc.rows, before, OdometrySource::kWindow);
  ASSERT_LT(sw1, sc.rows.size());
  // The primary fails. Standby: the running UKF takes over on the next row. Table 4.1 (the UKF
  // stopped in nominal): its dead reckoning bridges pre-nonideal until the restarted auxiliary
  // is ready.
  sc.odom.endSegment(sc.t, "failure detected: test", true);
  sc.status = EstimatorStatus::kLost;
  const size_t failed = sc.rows.size();
  sc.run(1.0);
  EXPECT_EQ(*sc.odom.odometryState(), OdometryState::kNonIdeal);
  const size_t sw2 = firstRowOf(sc.rows, failed, OdometrySource::kAux);
  ASSERT_LT(sw2, sc.rows.size());
  if (standby) {
    EXPECT_EQ(sw2, failed + 1);  // one row of pre-nonideal
  } else {
    EXPECT_GT(sw2, failed + 40);  // ready_after_s = 0.25 s on the primary's dead reckoning
  }
  for (size_t i = failed; i < sw2; ++i) EXPECT_EQ(*sc.rows[i].odometry_state, OdometryState::kPreNonIdeal);
  EXPECT_EQ(sc.odom.switchStats().switches, 2);

  // Continuous at both switches: the switch row against the previous row extrapolated (the
  // sources move at constant velocity here, so anything left is the switch's own).
  double dp = 0.0, dyaw = 0.0;
  steps(sc.rows, sw1, sw1 + 1, &dp, &dyaw);
  EXPECT_LT(dp, 1e-9);
  EXPECT_LT(dyaw, 1e-9);
  steps(sc.rows, sw2, sw2 + 1, &dp, &dyaw);
  EXPECT_LT(dp, 1e-9);
  EXPECT_LT(dyaw, 1e-9);
  EXPECT_LT(sc.odom.switchStats().max_position_step_m, 1e-9);
  EXPECT_LT(sc.odom.switchStats().max_yaw_step_rad, 1e-9);
  // The primary's 1 rad yaw is gone from the output: its rows continue the auxiliary's heading,
  // and its velocity is turned with it.
  const OdometryOutput &last_aux = sc.rows[sw1 - 1], &first_primary = sc.rows[sw1];
  EXPECT_NEAR(yawOf(first_primary.state.q.toRotationMatrix()), yawOf(last_aux.state.q.toRotationMatrix()), 1e-9);
  EXPECT_LT((first_primary.state.v - last_aux.state.v).norm(), 1e-3);
  EXPECT_LT((first_primary.state.p - last_aux.state.p).norm(), 0.01);  // one sample of motion
}

TEST(OdometrySwitching, BothWaysContinuousInPositionAndYaw) { switchBothWays(/*standby=*/true); }

TEST(OdometrySwitching, BothWaysContinuousWithTheAuxiliaryStoppedWhileNominal) {
  switchBothWays(/*standby=*/false);
}

TEST(OdometrySwitching, WithoutTheAuxiliaryNothingIsTagged) {
  ImuOptions imu;
  OdometryManager odom(OdometryOptions{}, imu, Pose(), true);
  EXPECT_FALSE(odom.auxEnabled());
  EXPECT_TRUE(odom.primaryEnabled());
  EXPECT_FALSE(odom.odometryState());
  EXPECT_FALSE(odom.takePrimaryRestart());
}

}  // namespace
}  // namespace msvio
