#include <cstdio>

#include <gtest/gtest.h>

#include "init/init_scene.h"
#include "msvio/core/so3.h"

namespace msvio {
namespace {

TEST(Triangulation, TwoViewExact) {
  const Pose T_wc0;
  const Pose T_wc1(expQuat(Eigen::Vector3d(0.05, -0.1, 0.02)), Eigen::Vector3d(0.5, 0.1, 0.0));
  const Eigen::Vector3d p(0.3, -0.2, 4.0);
  const Eigen::Vector3d c0 = T_wc0.inverse() * p, c1 = T_wc1.inverse() * p;
  const auto x = triangulateTwoView(T_wc0, T_wc1, c0.head<2>() / c0.z(), c1.head<2>() / c1.z());
  ASSERT_TRUE(x.ok());
  EXPECT_LT((*x - p).norm(), 1e-9);
}

TEST(Sfm, NoiseFreeWindowHasZeroReprojectionError) {
  const test::InitScene scene(10, 0.0, 0.2, 0.0, 3);
  std::vector<SfmFrame> frames;
  for (const auto& kf : scene.keyframes) frames.push_back(kf.observations);
  const auto sfm = solveSfm(frames, scene.focal, SfmOptions{});
  ASSERT_TRUE(sfm.ok()) << sfm.status().message();
  EXPECT_LT(sfm->rms_px, 1e-6);
  EXPECT_GT(sfm->landmarks.size(), 100u);
  // Up to scale, relative camera positions agree with the truth: compare distance ratios.
  const int l = sfm->reference_index;
  const size_t last = frames.size() - 1;
  const auto cam = [&](size_t k) {
    const double t = toSec(scene.keyframes[k].t_ns);
    return Pose(scene.traj.q(t), scene.traj.p(t)) * scene.T_bc;
  };
  const double true_base = (cam(last).p - cam(l).p).norm();
  const double sfm_base = (sfm->T_lc[last].p - sfm->T_lc[l].p).norm();
  for (size_t k = 0; k < frames.size(); ++k) {
    const double true_d = (cam(k).p - cam(l).p).norm() / true_base;
    const double sfm_d = (sfm->T_lc[k].p - sfm->T_lc[l].p).norm() / sfm_base;
    EXPECT_NEAR(sfm_d, true_d, 1e-6) << "keyframe " << k;
  }
}

TEST(Sfm, TooFewCorrespondencesIsReported) {
  std::vector<SfmFrame> frames(4);
  for (auto& f : frames) f.features[1] = Eigen::Vector2d(0.1, 0.1);
  const auto sfm = solveSfm(frames, 460.0, SfmOptions{});
  ASSERT_FALSE(sfm.ok());
  EXPECT_NE(sfm.status().message().find("shares 1 features"), std::string::npos) << sfm.status().message();
}

class InitializerSeeds : public ::testing::TestWithParam<uint32_t> {};

TEST_P(InitializerSeeds, RecoversMetricStateGravityAndGyroBias) {
  const test::InitScene scene(11, 0.5, 0.2, 0.5, GetParam());
  ImuOptions imu_opts;
  auto imu = scene.preintegrations(imu_opts);
  const InitResult r = initialize(scene.keyframes, imu, scene.T_bc, scene.focal, InitializerOptions{});
  ASSERT_TRUE(r.success) << r.message;
  // SfM rotations carry ~1 mrad of noise per keyframe at 0.5 px, i.e. a few mrad/s over 0.2 s.
  EXPECT_LT((r.gyro_bias - scene.b_w).norm(), 4e-3) << r.gyro_bias.transpose();
  double max_p = 0, max_v = 0, max_tilt_deg = 0;
  for (size_t k = 0; k < r.states.size(); ++k) {
    const Pose truth = scene.truthInInitFrame(k);
    max_p = std::max(max_p, (r.states[k].p - truth.p).norm());
    max_v = std::max(max_v, (r.states[k].v - scene.truthVelocityInInitFrame(k)).norm());
    const Eigen::Vector3d dtheta = logQuat(Eigen::Quaterniond(truth.q.conjugate() * r.states[k].q));
    max_tilt_deg = std::max(max_tilt_deg, dtheta.norm() * 180.0 / M_PI);
  }
  // 0.5 px noise, 2 s window, unknown accelerometer bias (0.028 m/s^2): centimetre-level.
  RecordProperty("max_position_error_m", std::to_string(max_p));
  std::printf("seed %u: |db_w| %.4f rad/s, max |dp| %.4f m, max |dv| %.4f m/s, max tilt %.3f deg, scale %.4f\n",
              GetParam(), (r.gyro_bias - scene.b_w).norm(), max_p, max_v, max_tilt_deg, r.scale);
  EXPECT_LT(max_p, 0.05);
  EXPECT_LT(max_v, 0.06);
  EXPECT_LT(max_tilt_deg, 0.6);
  EXPECT_GT(r.landmarks_w.size(), 100u);
  // Landmarks in the world frame land near the truth (expressed in the init frame).
  const Pose T0 = scene.truthInInitFrame(0);
  const double t0 = toSec(scene.keyframes[0].t_ns);
  const Pose T_init_w = T0 * Pose(scene.traj.q(t0), scene.traj.p(t0)).inverse();
  std::vector<double> errors;
  for (const auto& [id, l] : r.landmarks_w) errors.push_back((l - T_init_w * scene.landmarks[id]).norm());
  std::nth_element(errors.begin(), errors.begin() + errors.size() / 2, errors.end());
  EXPECT_LT(errors[errors.size() / 2], 0.1);
}

INSTANTIATE_TEST_SUITE_P(Seeds, InitializerSeeds, ::testing::Values(1u, 2u, 3u));

TEST(Initializer, StaticWindowWaitsForMotion) {
  const test::InitScene scene(11, 0.5, 0.2, 0.5, 9, /*static_body=*/true);
  ImuOptions imu_opts;
  auto imu = scene.preintegrations(imu_opts);
  const InitResult r = initialize(scene.keyframes, imu, scene.T_bc, scene.focal, InitializerOptions{});
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.failure, InitFailure::kNotEnoughExcitation);
  EXPECT_LT(r.excitation, 0.01);
  EXPECT_NE(r.message.find("waiting for motion"), std::string::npos);
}

}  // namespace
}  // namespace msvio
