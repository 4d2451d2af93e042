// OdometryManager (odom/odometry_manager.h): segments, chaining (4.4.2) onto the dead-reckoned
// pose or, after an IMU gap, the last published pose; IMU-rate output only while tracking; the
// covariance rotated with the chain.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "msvio/core/so3.h"
#include "msvio/odom/odometry_manager.h"

namespace msvio {
namespace {

constexpr Timestamp kDt = 5'000'000;  // 200 Hz

/// A stationary IMU: gravity up on the accelerometer, no rotation.
std::vector<ImuSample> restingImu(Timestamp t0, Timestamp t1) {
  std::vector<ImuSample> out;
  for (Timestamp t = t0; t <= t1; t += kDt) {
    ImuSample s;
    s.t_ns = t;
    s.acc = Eigen::Vector3d(0, 0, 9.81);
    out.push_back(s);
  }
  return out;
}

NavState stateAt(Timestamp t, const Eigen::Vector3d& p, double yaw) {
  NavState x;
  x.t_ns = t;
  x.p = p;
  x.q = Eigen::Quaterniond(rotZ(yaw));
  x.v.setZero();
  return x;
}

struct Fixture {
  ImuOptions imu;
  OdometryManager odom;
  std::vector<OdometryOutput> keyframes, imu_rate;
  std::vector<std::string> events;
  std::vector<ImuSample> samples;
  explicit Fixture(bool chain = true)
      : odom(chainOptions(chain), withGravity(), Pose(), /*imu_is_body=*/true) {
    odom.setKeyframeCallback([this](const OdometryOutput& o) { keyframes.push_back(o); });
    odom.setImuRateCallback([this](const OdometryOutput& o) { imu_rate.push_back(o); });
    odom.setEventSink([this](Timestamp, const std::string& e) { events.push_back(e); });
  }
  static OdometryOptions chainOptions(bool chain) {
    OdometryOptions o;
    o.chain_segments = chain;
    return o;
  }
  static ImuOptions withGravity() {
    ImuOptions o;
    o.gravity_magnitude = 9.81;
    return o;
  }
  void feed(Timestamp t0, Timestamp t1, EstimatorStatus st) {
    for (const ImuSample& s : restingImu(t0, t1)) {
      samples.push_back(s);
      const bool propagated = odom.propagate(s);
      odom.publishImuRate(s, propagated, st);
    }
  }
  void begin(const NavState& x) {
    SourceState first;
    first.x = x;
    odom.beginSegment(first, samples);
  }
  void keyframe(const NavState& x, const Eigen::MatrixXd& cov = Eigen::MatrixXd()) {
    SourceState kf;
    kf.x = x;
    kf.covariance = cov;
    odom.publishKeyframe(kf, EstimatorStatus::kTracking);
    odom.continueFrom(x);
  }
};

TEST(OdometryManager, SegmentsOpenAndCloseWithTheirReasons) {
  Fixture f;
  EXPECT_EQ(f.odom.currentSegment(), -1);
  f.feed(0, 1'000'000'000, EstimatorStatus::kInitializing);
  EXPECT_TRUE(f.imu_rate.empty());  // nothing before a segment
  f.begin(stateAt(1'000'000'000, Eigen::Vector3d::Zero(), 0.0));
  f.keyframe(stateAt(1'000'000'000, Eigen::Vector3d::Zero(), 0.0));
  f.feed(1'000'000'000 + kDt, 2'000'000'000, EstimatorStatus::kTracking);
  EXPECT_EQ(f.imu_rate.size(), 200u);
  f.odom.endSegment(2'000'000'000, "failure detected: test", true);
  f.feed(2'000'000'000 + kDt, 2'500'000'000, EstimatorStatus::kLost);
  EXPECT_EQ(f.imu_rate.size(), 200u);  // not tracking: nothing at IMU rate
  ASSERT_EQ(f.odom.segments().size(), 1u);
  const TrackingSegment& s = f.odom.segments()[0];
  EXPECT_EQ(s.keyframes, 1);
  EXPECT_EQ(s.t_begin_ns, 1'000'000'000);
  EXPECT_EQ(s.t_end_ns, 1'000'000'000);
  EXPECT_EQ(s.t_reset_ns, 2'000'000'000);
  EXPECT_EQ(s.end_reason, "failure detected: test");
  EXPECT_EQ(f.keyframes[0].segment, 0);
}

TEST(OdometryManager, NewSegmentIsChainedOntoTheDeadReckonedPose) {
  Fixture f;
  f.feed(0, 1'000'000'000, EstimatorStatus::kInitializing);
  const NavState first = stateAt(1'000'000'000, Eigen::Vector3d(1, 2, 0.5), 0.3);
  f.begin(first);
  f.keyframe(first);
  f.odom.endSegment(1'000'000'000, "reset", true);  // dead reckoning goes on from the keyframe
  f.feed(1'000'000'000 + kDt, 3'000'000'000, EstimatorStatus::kLost);
  // The re-initialized source has its own level frame: origin and yaw differ.
  const NavState second = stateAt(3'000'000'000, Eigen::Vector3d(-4, 0, 0.5), -1.0);
  f.begin(second);
  f.keyframe(second);
  ASSERT_EQ(f.keyframes.size(), 2u);
  ASSERT_FALSE(f.events.empty());
  EXPECT_NE(
      f.events.back().find("segment 1 continues the previous frame: aligned to the IMU dead-reckoned pose"),
      std::string::npos)
      << f.events.back();
  // At rest the dead-reckoned pose is the last keyframe's (up to the propagation's rounding): the
  // chained output continues it in position and yaw.
  const NavState& out = f.keyframes[1].state;
  EXPECT_NEAR((out.p - first.p).norm(), 0.0, 1e-6);
  EXPECT_NEAR(yawOf(out.q.toRotationMatrix()), 0.3, 1e-9);
  EXPECT_EQ(f.keyframes[1].segment, 1);
}

TEST(OdometryManager, AfterAnImuGapTheChainUsesTheLastPublishedPose) {
  Fixture f;
  f.feed(0, 1'000'000'000, EstimatorStatus::kInitializing);
  const NavState first = stateAt(1'000'000'000, Eigen::Vector3d(1, 0, 0), 0.5);
  f.begin(first);
  f.keyframe(first);
  f.odom.stopDeadReckoning();
  f.odom.endSegment(1'000'000'000, "IMU gap", false);
  f.feed(3'000'000'000, 4'000'000'000, EstimatorStatus::kLost);
  const NavState second = stateAt(4'000'000'000, Eigen::Vector3d(7, 7, 0), 0.0);
  f.begin(second);
  EXPECT_NE(f.events.back().find("the last published pose"), std::string::npos) << f.events.back();
  Eigen::MatrixXd cov = Eigen::MatrixXd::Identity(15, 15);
  cov(0, 0) = 4.0;  // σ_x = 2 m in the source's frame: turned by the chain's 0.5 rad yaw
  f.keyframe(second, cov);
  const OdometryOutput& o = f.keyframes.back();
  EXPECT_NEAR((o.state.p - first.p).norm(), 0.0, 1e-12);
  EXPECT_NEAR(o.covariance(0, 0), 4.0 * std::cos(0.5) * std::cos(0.5) + std::sin(0.5) * std::sin(0.5), 1e-12);
  EXPECT_NEAR(o.covariance(3, 3), 1.0, 1e-15);  // δθ is body-frame: unchanged
}

TEST(OdometryManager, WithoutChainingEachSegmentKeepsItsFrame) {
  Fixture f(/*chain=*/false);
  f.feed(0, 1'000'000'000, EstimatorStatus::kInitializing);
  f.begin(stateAt(1'000'000'000, Eigen::Vector3d(1, 0, 0), 0.5));
  f.keyframe(stateAt(1'000'000'000, Eigen::Vector3d(1, 0, 0), 0.5));
  f.odom.endSegment(1'000'000'000, "reset", true);
  f.feed(1'000'000'000 + kDt, 2'000'000'000, EstimatorStatus::kLost);
  const NavState second = stateAt(2'000'000'000, Eigen::Vector3d(7, 7, 0), 0.0);
  f.begin(second);
  f.keyframe(second);
  EXPECT_TRUE(f.events.empty());
  EXPECT_EQ(f.keyframes.back().state.p, second.p);
}

TEST(OdometryManager, OutputsAreInTheBodyFrame) {
  ImuOptions imu;
  const Pose T_bi(Eigen::Quaterniond(rotZ(M_PI / 2)), Eigen::Vector3d(0.05, 0, 0));
  OdometryManager odom(OdometryOptions{}, imu, T_bi, /*imu_is_body=*/false);
  EXPECT_TRUE(odom.needsAngularRate());
  std::vector<OdometryOutput> out;
  odom.setKeyframeCallback([&](const OdometryOutput& o) { out.push_back(o); });
  SourceState kf;
  kf.x = stateAt(0, Eigen::Vector3d(1, 2, 3), 0.0);
  kf.omega_i = Eigen::Vector3d(0, 0, 1);
  odom.beginSegment(kf, {});
  odom.publishKeyframe(kf, EstimatorStatus::kTracking);
  ASSERT_EQ(out.size(), 1u);
  const Pose T_ib = T_bi.inverse();
  EXPECT_NEAR((out[0].state.p - (kf.x.p + T_ib.p)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((out[0].state.v - kf.omega_i.cross(T_ib.p)).norm(), 0.0, 1e-12);  // lever-arm velocity
}

}  // namespace
}  // namespace msvio
