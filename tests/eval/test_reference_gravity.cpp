#include "msvio/eval/reference_gravity.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "msvio/core/so3.h"

namespace msvio::eval {
namespace {

constexpr double kDeg = M_PI / 180.0;

/// A levelled flight: position, its second derivative and attitude in closed form. The IMU is
/// mounted x-up (EuRoC's V1 mounting) so gravity falls on its x axis.
struct Flight {
  static Eigen::Vector3d position(double t) {
    return {1.5 * std::sin(0.5 * t), 1.0 * std::sin(0.7 * t + 1.0), 1.0 + 0.3 * std::sin(0.9 * t)};
  }
  static Eigen::Vector3d acceleration(double t) {
    return {-1.5 * 0.25 * std::sin(0.5 * t), -1.0 * 0.49 * std::sin(0.7 * t + 1.0), -0.3 * 0.81 * std::sin(0.9 * t)};
  }
  static Eigen::Matrix3d attitude(double t) {
    const Eigen::Matrix3d x_up = expSO3(Eigen::Vector3d(0.0, -M_PI / 2 + 0.4, 0.0));
    return expSO3(Eigen::Vector3d(0.3 * std::sin(0.6 * t), 0.25 * std::sin(0.8 * t + 0.5), 0.8 * std::sin(0.3 * t))) *
           x_up;
  }
};

struct Recording {
  Trajectory gt;              ///< in the tilted reference frame
  std::vector<ImuSample> imu;  ///< specific force of the levelled flight, with bias and noise
};

/// The flight seen by a reference frame tilted by R_ref_level (the ground truth), with an IMU at
/// 200 Hz (bias b_a, white noise sigma_acc) and the ground truth at 100 Hz.
Recording record(const Eigen::Matrix3d& R_ref_level, const Eigen::Vector3d& b_a, double sigma_acc, double duration,
                 std::uint64_t seed) {
  const Eigen::Vector3d g(0.0, 0.0, -9.81);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  Recording r;
  for (Timestamp t = 0; t <= static_cast<Timestamp>(duration * 1e9); t += 10'000'000) {
    const double s = t * 1e-9;
    r.gt.push_back({t, Pose(Eigen::Quaterniond(R_ref_level * Flight::attitude(s)).normalized(),
                            R_ref_level * Flight::position(s))});
  }
  for (Timestamp t = 0; t <= static_cast<Timestamp>(duration * 1e9); t += 5'000'000) {
    const double s = t * 1e-9;
    ImuSample m;
    m.t_ns = t;
    m.acc = Flight::attitude(s).transpose() * (Flight::acceleration(s) - g) + b_a +
            sigma_acc * Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    r.imu.push_back(m);
  }
  return r;
}

TEST(ReferenceGravity, RecoversATiltedReferenceFrameAndTheAccelerometerBias) {
  // A Vicon-like frame tilted 0.3° about a horizontal axis and turned 40° about the vertical.
  const Eigen::Matrix3d R_ref_level =
      expSO3(Eigen::Vector3d(0.0, 0.0, 40.0 * kDeg)) * expSO3(Eigen::Vector3d(0.6, 0.8, 0.0) * (0.3 * kDeg));
  const Eigen::Vector3d b_a(-0.02, 0.14, 0.09);
  const Recording r = record(R_ref_level, b_a, 0.02, 60.0, 3);
  Result<ReferenceGravity> g = estimateReferenceGravity(r.gt, r.imu, {});
  ASSERT_TRUE(g.ok()) << g.status().message();
  EXPECT_NEAR(g->tilt_deg, 0.3, 0.01);
  EXPECT_LT(g->tilt_sigma_deg, 0.01);
  EXPECT_LT((g->acc_bias - b_a).norm(), 0.01);
  EXPECT_NEAR(g->gravity.norm(), 9.81, 0.02);
  EXPECT_GE(g->windows, 100);
  // R_level undoes the tilt and adds no turn about the vertical: R_level R_ref_level is a turn about z
  // (the reference's own heading, which a 4-DOF alignment handles), its tilt below 0.01°.
  const Eigen::Matrix3d residual = g->R_level * R_ref_level;
  EXPECT_LT(std::acos(std::clamp(residual(2, 2), -1.0, 1.0)), 0.01 * kDeg);
  const Eigen::Matrix3d R_turn_true = expSO3(Eigen::Vector3d(0.0, 0.0, 40.0 * kDeg));
  EXPECT_LT(logSO3(residual * R_turn_true.transpose()).norm(), 0.01 * kDeg);  // minimal: no added heading

  io::GroundTruth gt;
  gt.poses = r.gt;
  gt.velocity.assign(r.gt.size(), Eigen::Vector3d(1.0, 0.0, 0.0));
  levelGroundTruth(g->R_level, &gt);
  for (std::size_t k = 0; k < gt.poses.size(); k += 97) {
    const double s = gt.poses[k].t_ns * 1e-9;
    const Eigen::Matrix3d R_turn = g->R_level * R_ref_level;  // ≈ the 40° turn
    EXPECT_LT((gt.poses[k].pose.p - R_turn * Flight::position(s)).norm(), 1e-3 * (1.0 + Flight::position(s).norm()));
    EXPECT_LT(logSO3(gt.poses[k].pose.R().transpose() * R_turn * Flight::attitude(s)).norm(), 1e-9);
  }
  EXPECT_LT((gt.velocity[0] - g->R_level * Eigen::Vector3d(1.0, 0.0, 0.0)).norm(), 1e-12);
}

TEST(ReferenceGravity, ALevelReferenceStaysLevel) {
  const Recording r = record(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.1, -0.05, 0.2), 0.02, 40.0, 5);
  Result<ReferenceGravity> g = estimateReferenceGravity(r.gt, r.imu, {});
  ASSERT_TRUE(g.ok()) << g.status().message();
  EXPECT_LT(g->tilt_deg, 0.01);
}

TEST(ReferenceGravity, RefusesWhatItCannotMeasure) {
  const Recording r = record(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), 0.02, 40.0, 7);
  // Too short for six windows.
  std::vector<ImuSample> short_imu(r.imu.begin(), r.imu.begin() + 700);
  EXPECT_FALSE(estimateReferenceGravity(r.gt, short_imu, {}).ok());
  // A body that never rotates: gravity and bias cannot be told apart.
  Recording still = r;
  for (StampedPose& s : still.gt) s.pose.q = Eigen::Quaterniond::Identity();
  for (ImuSample& m : still.imu) {
    m.acc = Flight::acceleration(m.t_ns * 1e-9) - Eigen::Vector3d(0.0, 0.0, -9.81);
  }
  Result<ReferenceGravity> no_rotation = estimateReferenceGravity(still.gt, still.imu, {});
  ASSERT_FALSE(no_rotation.ok());
  EXPECT_NE(no_rotation.status().message().find("not separable"), std::string::npos);
  // An IMU that is not the one of this ground truth (its readings turned 20° about an axis normal to
  // gravity): its fit needs a 2.9 m/s² bias, refused by max_acc_bias.
  Recording wrong = r;
  for (ImuSample& m : wrong.imu) m.acc = expSO3(Eigen::Vector3d(0.0, 20.0 * kDeg, 0.0)) * m.acc;
  Result<ReferenceGravity> mismatch = estimateReferenceGravity(wrong.gt, wrong.imu, {});
  ASSERT_FALSE(mismatch.ok());
  EXPECT_NE(mismatch.status().message().find("bias"), std::string::npos);
  // An IMU gap inside every window.
  Recording gappy = r;
  gappy.imu.erase(std::remove_if(gappy.imu.begin(), gappy.imu.end(),
                                 [](const ImuSample& m) { return (m.t_ns / 1'000'000) % 500 < 100; }),
                  gappy.imu.end());
  EXPECT_FALSE(estimateReferenceGravity(gappy.gt, gappy.imu, {}).ok());
  ReferenceGravityOptions bad;
  bad.window = -1.0;
  EXPECT_FALSE(estimateReferenceGravity(r.gt, r.imu, bad).ok());
}

}  // namespace
}  // namespace msvio::eval
