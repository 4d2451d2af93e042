// Recorded trajectories (a GT file smoothed into a C2 spline) and the depth-sensor model.
#include <filesystem>

#include <gtest/gtest.h>

#include "msvio/core/so3.h"
#include "msvio/io/trajectory_io.h"
#include "msvio/sim/dataset.h"
#include "msvio/sim/random.h"

namespace msvio::sim {
namespace {
namespace fs = std::filesystem;

TEST(RecordedTrajectory, SmoothedSplineRecoversPoseVelocityAndRates) {
  // A known smooth flight, sampled at 200 Hz with 1 mm / 1 mrad noise, written as TUM.
  const auto truth = makeLissajousTrajectory({0, 0, 1.2}, {1.0, 1.0, 0.3}, 0.1, 20, 0.8, 0.1);
  Trajectory tum;
  Rng rng(5);
  for (int k = 0; k <= 4000; ++k) {
    const double t = k * 0.005;
    KinematicState s = truth->evaluate(t);
    Pose p = s.T_wb;
    p.p += 1e-3 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
    p.q = (p.q * expQuat(Eigen::Vector3d(1e-3 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal())))).normalized();
    tum.push_back({1'000'000'000 + fromSec(t), p});
  }
  const fs::path dir = fs::path(MSVIO_BINARY_DIR) / "sim_test_tmp";
  fs::create_directories(dir);
  const std::string file = (dir / "recorded.tum").string();
  ASSERT_TRUE(io::writeTumTrajectory(file, tum).ok());
  TrajectorySpec spec;
  spec.type = "recorded";
  spec.file = file;
  spec.smoothing_s = 0.1;
  auto traj = buildTrajectory(spec, 100.0);
  ASSERT_TRUE(traj.ok()) << traj.status().message();
  EXPECT_NEAR((*traj)->endTime(), 20.0, 1e-9);
  double ep = 0, ev = 0, ea = 0, er = 0, ew = 0, ea2 = 0;
  int n = 0;
  for (double t = 1.0; t < 19.0; t += 0.137) {
    const KinematicState a = (*traj)->evaluate(t), b = truth->evaluate(t);
    ep = std::max(ep, (a.T_wb.p - b.T_wb.p).norm());
    ev = std::max(ev, (a.v_w - b.v_w).norm());
    ea = std::max(ea, (a.a_w - b.a_w).norm());
    ea2 += (a.a_w - b.a_w).squaredNorm();
    ++n;
    er = std::max(er, logQuat(Eigen::Quaterniond(a.T_wb.q.conjugate() * b.T_wb.q)).norm());
    ew = std::max(ew, (a.omega_b - b.omega_b).norm());
  }
  const double ea_rms = std::sqrt(ea2 / n);
  std::printf("recorded vs truth (max): pos %.2g m, vel %.2g m/s, acc %.2g m/s^2 (rms %.2g), rot %.2g rad, "
              "gyro %.2g rad/s\n", ep, ev, ea, ea_rms, er, ew);
  // Derivatives usable for IMU simulation (speeds ~0.6 m/s, accelerations ~0.5 m/s^2, rates
  // ~0.5 rad/s). The acceleration error is the position noise through a second difference over
  // 0.1 s knots: ~0.06 m/s^2 rms per axis for 1 mm noise (measured 0.10 m/s^2 rms 3-D, 0.21 max).
  EXPECT_LT(ep, 3e-3);
  EXPECT_LT(ev, 0.02);
  EXPECT_LT(ea_rms, 0.15);  // measured 0.10
  EXPECT_LT(ea, 0.3);
  EXPECT_LT(er, 3e-3);
  EXPECT_LT(ew, 0.05);
}

TEST(DepthModel, RangeLimitsNoiseGrowthAndHoles) {
  cv::Mat z(200, 200, CV_32FC1);
  for (int y = 0; y < 200; ++y) {
    for (int x = 0; x < 200; ++x) z.at<float>(y, x) = x < 100 ? 1.0f : 4.0f;  // a step at x = 100
  }
  z.at<float>(5, 5) = 0.05f;   // closer than min_range
  z.at<float>(6, 6) = 12.0f;   // beyond max_range
  DepthSpec spec;
  spec.hole_fraction = 0.02;
  cv::Mat d;
  depthSensorModel(z, spec, 3, &d);
  ASSERT_EQ(d.type(), CV_16UC1);
  EXPECT_EQ(d.at<uint16_t>(5, 5), 0);
  EXPECT_EQ(d.at<uint16_t>(6, 6), 0);
  EXPECT_EQ(d.at<uint16_t>(50, 99), 0);   // flying pixels at the discontinuity
  EXPECT_EQ(d.at<uint16_t>(50, 100), 0);
  // Noise σ = c z²: 2 mm at 1 m, 32 mm at 4 m (within 10 %); holes ≈ 2 %.
  auto stats = [&](int x0, int x1, double zt, double* sd, double* holes) {
    double s = 0, s2 = 0;
    int n = 0, h = 0;
    for (int y = 10; y < 200; ++y) {
      for (int x = x0; x < x1; ++x) {
        const int v = d.at<uint16_t>(y, x);
        if (v == 0) {
          ++h;
          continue;
        }
        const double e = v * spec.scale_m - zt;
        s += e;
        s2 += e * e;
        ++n;
      }
    }
    *sd = std::sqrt(s2 / n - (s / n) * (s / n));
    *holes = static_cast<double>(h) / (h + n);
  };
  double sd1, h1, sd4, h4;
  stats(10, 90, 1.0, &sd1, &h1);
  stats(110, 190, 4.0, &sd4, &h4);
  // At 1 m the 1 mm quantization adds 1/12 mm² of variance.
  EXPECT_NEAR(std::sqrt(sd1 * sd1 - 1e-6 / 12), 0.002, 0.0003);
  EXPECT_NEAR(sd4, 0.032, 0.0032);
  EXPECT_NEAR(h1, 0.02, 0.005);
  EXPECT_NEAR(h4, 0.02, 0.005);
}

}  // namespace
}  // namespace msvio::sim
