// AuxEstimator (aux/aux_estimator.h, thesis 4.3): on synthetic IMU, range and downward-camera
// tracks of a level flight at constant velocity it converges to the true velocity and altitude
// from a zero start; clamped (rest) it holds position and yaw; the attitude filter levels itself.
#include <gtest/gtest.h>

#include <random>

#include "msvio/aux/aux_estimator.h"
#include "msvio/core/so3.h"

namespace msvio {
namespace {

const Pose kTic(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())), Eigen::Vector3d(0, 0, -0.05));
const Pose kTir(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())), Eigen::Vector3d(0.02, 0, -0.06));

AuxSensors sensors() {
  AuxSensors s;
  s.T_ir = kTir;
  s.T_ic = kTic;
  return s;
}

/// Level flight p(t) = p0 + v t (IMU frame = body, yaw `yaw`), with ground points on z = 0.
struct Flight {
  Eigen::Vector3d p0{0, 0, 1.0}, v{0.3, -0.2, 0.0};
  double yaw = 0.4;
  std::vector<Eigen::Vector3d> ground;
  std::mt19937 rng{7};
  Flight() {
    std::uniform_real_distribution<double> U(-4.0, 4.0);
    for (int k = 0; k < 3000; ++k) ground.emplace_back(U(rng), U(rng), 0.0);
  }
  FeatureFrame frame(double t) const {
    FeatureFrame f;
    f.t_ns = static_cast<Timestamp>(std::llround(t * 1e9));
    const Eigen::Matrix3d R_wc = rotZ(yaw) * kTic.R();
    const Eigen::Vector3d c = p0 + v * t + rotZ(yaw) * kTic.p;
    for (size_t k = 0; k < ground.size(); ++k) {
      const Eigen::Vector3d X = R_wc.transpose() * (ground[k] - c);
      if (X.z() <= 0.1) continue;
      const Eigen::Vector2d xn = X.head<2>() / X.z();
      if (xn.cwiseAbs().maxCoeff() > 0.5) continue;
      FeatureObservation o;
      o.id = static_cast<int64_t>(k);
      o.xn = xn;
      f.features.push_back(o);
    }
    return f;
  }
  double range(double t) const {
    const Eigen::Vector3d o = p0 + v * t + rotZ(yaw) * kTir.p;
    return o.z();  // level: the sensor points straight down
  }
};

void run(AuxEstimator& aux, const Flight& fl, double t0, double t1, const Eigen::Vector3d& gyro_bias) {
  for (int k = static_cast<int>(std::llround(t0 * 200)); k <= static_cast<int>(std::llround(t1 * 200)); ++k) {
    const double t = k / 200.0;
    ImuSample s;
    s.t_ns = static_cast<Timestamp>(k) * 5'000'000;
    s.acc = Eigen::Vector3d(0, 0, 9.81);
    s.gyro = gyro_bias;
    aux.addImu(s);
    if (k % 4 == 0) aux.addRange(RangeSample{s.t_ns, fl.range(t)});
    if (k % 10 == 0) aux.addFeatures(fl.frame(t), s.t_ns);
  }
}

TEST(AuxEstimator, ConvergesToTheFlowVelocityAndTheRangeAltitude) {
  const Flight fl;
  AuxEstimator aux(AuxOptions{}, sensors());
  std::vector<std::string> events;
  aux.setEventSink([&](Timestamp, const std::string& e) { events.push_back(e); });
  run(aux, fl, 0.0, 4.0, Eigen::Vector3d::Zero());
  const auto st = aux.state();
  ASSERT_TRUE(st);
  ASSERT_EQ(events.size(), 1u);
  EXPECT_NE(events[0].find("started"), std::string::npos);
  // The auxiliary frame's yaw is the filter's start (0); the flight's yaw is 0.4.
  const Eigen::Vector3d v_a = rotZ(-fl.yaw) * fl.v;
  EXPECT_LT((st->x.v - v_a).norm(), 0.01);
  EXPECT_NEAR(st->x.p.z(), 1.0, 0.01);
  EXPECT_GT(aux.stats().flow_accepted, 35);
  // Started at rest while moving: the first velocities fail the gate until the streak rule.
  EXPECT_LE(aux.stats().flow_gated, AuxOptions{}.velocity_gate_streak);
  EXPECT_EQ(aux.stats().flow_too_few + aux.stats().flow_not_planar, 0)
      << aux.stats().flow_too_few << " " << aux.stats().flow_not_planar << " " << aux.stats().flow_gated << " "
      << aux.stats().flow_too_low;
  EXPECT_GT(aux.stats().range_accepted, 190);
  // The covariance is symmetric, positive, and the velocity sigma is below 5 cm/s.
  EXPECT_LT((st->covariance - st->covariance.transpose()).norm(), 1e-12);
  EXPECT_GT(st->covariance.diagonal().minCoeff(), 0.0);
  EXPECT_LT(std::sqrt(st->covariance(6, 6)), 0.05);
}

TEST(AuxEstimator, ClampedItHoldsPositionAndYaw) {
  Flight fl;
  fl.v.setZero();
  fl.p0 = Eigen::Vector3d(0, 0, 0.12);
  AuxEstimator aux(AuxOptions{}, sensors());
  aux.setClamped(true);
  const Eigen::Vector3d bias(0.0, 0.0, 0.01);  // an unobservable yaw-rate bias
  run(aux, fl, 0.0, 10.0, bias);
  auto st = aux.state();
  ASSERT_TRUE(st);
  EXPECT_EQ(st->x.p.head<2>().norm(), 0.0);
  EXPECT_NEAR(yawOf(st->x.q.toRotationMatrix()), 0.0, 1e-12);
  EXPECT_NEAR(st->x.p.z(), 0.12, 0.01);
  aux.setClamped(false);
  run(aux, fl, 10.005, 12.0, bias);
  st = aux.state();
  EXPECT_NEAR(yawOf(st->x.q.toRotationMatrix()), 0.02, 2e-3);  // 2 s of the bias
}

TEST(AuxEstimator, AtRestTheHeightIsHeldOnceReadyAndReleasedAfterwards) {
  // On the ground with 1 cm range noise: held, the published height does not move after the
  // filter is ready; not held, it follows the running mean of the readings. Unclamped, the held
  // height's offset fades out (height_release_s) to the unheld estimate.
  Flight fl;
  fl.v.setZero();
  fl.p0 = Eigen::Vector3d(0, 0, 0.12);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.01);
  AuxOptions held_opts, free_opts;
  free_opts.hold_height_at_rest = false;
  AuxEstimator held(held_opts, sensors()), free(free_opts, sensors());
  double held_spread = 0.0, free_spread = 0.0, z_held0 = 0.0, z_free0 = 0.0;
  bool first = true;
  for (int k = 0; k <= 200 * 8; ++k) {
    const double t = k / 200.0;
    ImuSample s;
    s.t_ns = static_cast<Timestamp>(k) * 5'000'000;
    s.acc = Eigen::Vector3d(0, 0, 9.81);
    s.gyro.setZero();
    if (k == 200 * 4) {  // takeoff: the state machine unclamps
      held.setClamped(false);
      free.setClamped(false);
    } else if (k == 0) {
      held.setClamped(true);
      free.setClamped(true);
    }
    held.addImu(s);
    free.addImu(s);
    if (k % 4 == 0) {
      const RangeSample r{s.t_ns, fl.range(t) + noise(rng)};
      held.addRange(r);
      free.addRange(r);
    }
    if (!held.ready() || k >= 200 * 4) continue;
    const double zh = held.state()->x.p.z(), zf = free.state()->x.p.z();
    if (first) {
      z_held0 = zh;
      z_free0 = zf;
      first = false;
    }
    held_spread = std::max(held_spread, std::abs(zh - z_held0));
    free_spread = std::max(free_spread, std::abs(zf - z_free0));
  }
  EXPECT_EQ(held_spread, 0.0);
  EXPECT_GT(free_spread, 1e-3);  // what is held: millimetres of convergence
  EXPECT_NEAR(held.state()->x.p.z(), 0.12, 0.01);
  // 4 s = 4 time constants after the rest: the offset is down to e^-4 of what it was.
  const double dz = std::abs(held.state()->x.p.z() - free.state()->x.p.z());
  EXPECT_LT(dz, 0.02 * free_spread + 1e-4);
}

TEST(AttitudeFilter, LevelsFromATiltedStartAndLearnsTheGyroBias) {
  AttitudeFilterOptions o;
  o.gain = 1.0;
  o.bias_gain = 0.1;
  AttitudeFilter f(o, 9.81);
  const Eigen::Matrix3d R_wi = Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                               Eigen::AngleAxisd(-0.1, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Vector3d bias(0.01, -0.02, 0.0);
  for (int k = 0; k < 200 * 60; ++k) {
    ImuSample s;
    s.t_ns = static_cast<Timestamp>(k) * 5'000'000;
    s.acc = R_wi.transpose() * Eigen::Vector3d(0, 0, 9.81);
    s.gyro = bias;
    f.add(s);
  }
  const Eigen::Matrix3d R = f.q_wi().toRotationMatrix();
  EXPECT_NEAR(std::atan2(R(2, 1), R(2, 2)), std::atan2(R_wi(2, 1), R_wi(2, 2)), 1e-3);
  EXPECT_NEAR(f.pitch(), -std::asin(R_wi(2, 0)), 1e-3);
  // Only the bias about the world's horizontal axes is observable from gravity.
  EXPECT_LT((R_wi * (f.gyroBias() - bias)).head<2>().norm(), 2e-3);
}

TEST(AttitudeFilter, TheEstimatedLinearAccelerationKeepsATiltedAcceleratingVehicleTilted) {
  // A multirotor accelerating at a along world x, tilted so that its thrust (body z) gives it:
  // the accelerometer sees (0, 0, √(g² + a²)) in the body whatever the tilt, so the plain filter
  // pulls pitch towards level; told the linear acceleration it keeps the true pitch atan(a/g).
  const double g = 9.81, a = 1.5;
  const double pitch = std::atan2(a, g);
  const Eigen::Matrix3d R_wi = Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()).toRotationMatrix();
  auto run = [&](bool compensate, const Eigen::Vector3d& a_lin_w) {
    AttitudeFilterOptions o;
    o.compensate_acceleration = compensate;
    o.acc_norm_tolerance = 0.2;  // the uncompensated |â| is 1.2 % above g: corrected too
    o.bias_gain = 0.0;           // the tilt alone (a gyro-bias loop would settle more slowly)
    AttitudeFilter f(o, g);
    for (int k = 0; k < 200 * 30; ++k) {
      ImuSample s;
      s.t_ns = static_cast<Timestamp>(k) * 5'000'000;
      s.acc = R_wi.transpose() * (Eigen::Vector3d(a, 0, 0) + Eigen::Vector3d(0, 0, g));
      s.gyro.setZero();
      if (k == 0) s.acc = R_wi.transpose() * Eigen::Vector3d(0, 0, g);  // starts from the true tilt
      f.add(s, a_lin_w);
    }
    return f.pitch();
  };
  EXPECT_NEAR(run(true, Eigen::Vector3d(a, 0, 0)), pitch, 1e-4);
  EXPECT_NEAR(run(true, Eigen::Vector3d::Zero()), 0.0, 1e-3);    // no estimate: the plain filter
  EXPECT_NEAR(run(false, Eigen::Vector3d(a, 0, 0)), 0.0, 1e-3);  // compensation off: ignored
}

}  // namespace
}  // namespace msvio
