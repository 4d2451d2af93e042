// RangeAltitude (aux/range_altitude.h, thesis 4.3.2): the tilt correction (4.37) against a ray
// cast onto level ground, its Jacobian against central differences, and the outlier rejection.
#include <gtest/gtest.h>

#include <random>

#include "msvio/aux/range_altitude.h"

namespace msvio {
namespace {

Eigen::Matrix3d rollPitch(double roll, double pitch) {
  return (Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Pose downward(const Eigen::Vector3d& p) {
  return Pose(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX())), p);
}

TEST(RangeAltitude, TiltCorrectionRecoversTheHeightOfARayCast) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int k = 0; k < 50; ++k) {
    const Pose T_ir(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI + 0.1 * U(rng), Eigen::Vector3d(U(rng), U(rng), 0.2).normalized())),
                    Eigen::Vector3d(0.05 * U(rng), 0.05 * U(rng), -0.06 + 0.02 * U(rng)));
    const double h = 1.0 + 0.8 * U(rng), roll = 0.4 * U(rng), pitch = 0.4 * U(rng), yaw = 3.0 * U(rng);
    const Eigen::Matrix3d R_wi = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * rollPitch(roll, pitch);
    // Ray from the sensor at p_wi + R_wi p_ir along R_wi d_ir down to z = 0.
    const Eigen::Vector3d o = Eigen::Vector3d(0.3, -0.2, h) + R_wi * T_ir.p;
    const Eigen::Vector3d d = R_wi * (T_ir.q * Eigen::Vector3d::UnitZ());
    ASSERT_LT(d.z(), 0.0);
    const double r = -o.z() / d.z();
    EXPECT_NEAR(tiltCorrectedAltitude(T_ir, r, roll, pitch), h, 1e-12);
  }
  // The thesis' mounting: r cos φ cos θ plus the offset (4.37).
  EXPECT_NEAR(tiltCorrectedAltitude(downward(Eigen::Vector3d::Zero()), 2.0, 0.1, 0.2),
              2.0 * std::cos(0.1) * std::cos(0.2), 1e-12);
}

TEST(RangeAltitude, JacobianMatchesCentralDifferences) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int k = 0; k < 50; ++k) {
    const Pose T_ir(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI + 0.3 * U(rng), Eigen::Vector3d(U(rng), U(rng), U(rng)).normalized())),
                    Eigen::Vector3d(0.1 * U(rng), 0.1 * U(rng), 0.1 * U(rng)));
    const Eigen::Vector3d x(1.5 + U(rng), 0.5 * U(rng), 0.5 * U(rng));  // r, φ, θ
    Eigen::RowVector3d J;
    (void)tiltCorrectedAltitude(T_ir, x(0), x(1), x(2), &J);
    const double h = 1e-6;
    for (int i = 0; i < 3; ++i) {
      Eigen::Vector3d xp = x, xm = x;
      xp(i) += h;
      xm(i) -= h;
      const double num = (tiltCorrectedAltitude(T_ir, xp(0), xp(1), xp(2)) -
                          tiltCorrectedAltitude(T_ir, xm(0), xm(1), xm(2))) / (2 * h);
      EXPECT_NEAR(J(i), num, 1e-7) << "sample " << k << " column " << i;
    }
  }
}

struct Feed {
  RangeAltitude ra;
  Timestamp t = 0;
  Feed() : ra(RangeAltitudeOptions{}, downward(Eigen::Vector3d::Zero()), 8.0, 0.01) {}
  std::optional<AltitudeObservation> add(double r, RangeAltitude::Verdict* v) {
    t += 20'000'000;  // 50 Hz
    return ra.add(RangeSample{t, r}, 0.0, 0.0, v);
  }
};

TEST(RangeAltitude, RejectsSpikesAndMissingReturns) {
  Feed f;
  RangeAltitude::Verdict v;
  for (int k = 0; k < 10; ++k) ASSERT_TRUE(f.add(1.0 + 0.001 * k, &v));
  EXPECT_FALSE(f.add(0.3, &v));  // an object passing below for 3 readings
  EXPECT_EQ(v, RangeAltitude::Verdict::kJump);
  EXPECT_FALSE(f.add(0.31, &v));
  EXPECT_FALSE(f.add(0.3, &v));
  EXPECT_FALSE(f.add(0.0, &v));
  EXPECT_EQ(v, RangeAltitude::Verdict::kNoReturn);
  EXPECT_FALSE(f.add(9.0, &v));
  EXPECT_EQ(v, RangeAltitude::Verdict::kOutOfRange);
  const auto ok = f.add(1.01, &v);
  ASSERT_TRUE(ok);
  EXPECT_EQ(v, RangeAltitude::Verdict::kAccepted);
  EXPECT_NEAR(ok->z, 1.01, 1e-12);
  EXPECT_NEAR(ok->var, 1e-4, 1e-12);  // σ_r² at zero tilt
  EXPECT_EQ(f.ra.groundOffset(), 0.0);
}

TEST(RangeAltitude, AFloorStepMovesTheGroundAndKeepsTheAltitudeContinuous) {
  Feed f;
  RangeAltitude::Verdict v;
  for (int k = 0; k < 10; ++k) ASSERT_TRUE(f.add(1.0, &v));
  // Flying onto a 0.4 m platform: the range drops and stays.
  for (int k = 0; k < RangeAltitudeOptions{}.jump_accept_samples - 1; ++k) {
    EXPECT_FALSE(f.add(0.6, &v));
    EXPECT_EQ(v, RangeAltitude::Verdict::kJump);
  }
  const auto step = f.add(0.6, &v);
  ASSERT_TRUE(step);
  EXPECT_EQ(v, RangeAltitude::Verdict::kGroundStep);
  EXPECT_NEAR(step->z, 1.0, 1e-12);
  EXPECT_NEAR(f.ra.groundOffset(), 0.4, 1e-12);
  const auto next = f.add(0.65, &v);  // climbing 5 cm above the platform
  ASSERT_TRUE(next);
  EXPECT_NEAR(next->z, 1.05, 1e-12);
}

TEST(RangeAltitude, FollowsAFastClimbWithoutCallingItAJump) {
  Feed f;
  RangeAltitude::Verdict v;
  double r = 0.06;
  for (int k = 0; k < 100; ++k) {
    r += 1.5 * 0.02;  // 1.5 m/s
    ASSERT_TRUE(f.add(r, &v)) << k;
  }
}

}  // namespace
}  // namespace msvio
