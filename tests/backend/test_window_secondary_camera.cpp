// A secondary camera's observations added to keyframes already in the window
// (SlidingWindow::addObservations, thesis 5.3.2) and the master-camera parallax of the two-way
// marginalization (setParallaxCamera, 5.3.5). The second camera is a copy of the first (same
// calibration), its observations the first camera's relabelled, so its trails are known exactly.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "msvio/backend/sliding_window.h"
#include "synthetic_window.h"

namespace msvio {
namespace {

std::vector<WindowObservation> asCamera(std::vector<WindowObservation> obs, int cam, size_t every = 3) {
  std::vector<WindowObservation> out;
  for (size_t i = 0; i < obs.size(); i += every) {
    obs[i].cam_id = cam;
    out.push_back(obs[i]);
  }
  return out;
}

TEST(WindowSecondaryCamera, LateObservationsJoinTheirKeyframes) {
  const test::SyntheticFlight f(14);
  SlidingWindowOptions wo;
  wo.max_features =
      1000;  // every trail: the longest-first rule would otherwise fill the budget with camera 0's
  SlidingWindow w(wo, f.imu_opts, {f.cam, f.cam});
  std::vector<Preintegrator> pre;
  for (size_t k = 1; k < 6; ++k) pre.push_back(f.preintegration(k));
  ASSERT_TRUE(w.initialize({f.states.begin(), f.states.begin() + 6}, {f.obs.begin(), f.obs.begin() + 6},
                           std::move(pre), {})
                  .ok());
  // Keyframes 4 and 5 get camera 1's observations after the fact, 5 first (its trails anchor there).
  const auto late5 = asCamera(f.obs[5], 1);
  auto n5 = w.addObservations(f.states[5].t_ns, late5);
  ASSERT_TRUE(n5.ok());
  EXPECT_EQ(*n5, static_cast<int>(late5.size()));
  const auto late4 = asCamera(f.obs[4], 1);
  auto n4 = w.addObservations(f.states[4].t_ns, late4);
  ASSERT_TRUE(n4.ok());
  // A feature already anchored at keyframe 5 would get a new anchor at 4: skipped, the rest added.
  int shared = 0;
  for (const auto& o : late4) {
    for (const auto& p : late5) shared += o.feature_id == p.feature_id ? 1 : 0;
  }
  EXPECT_GT(shared, 0);
  EXPECT_EQ(*n4, static_cast<int>(late4.size()) - shared);
  // Twice the same observation: nothing new. An unknown stamp: nothing (keyframe gone).
  EXPECT_EQ(*w.addObservations(f.states[5].t_ns, late5), 0);
  EXPECT_EQ(*w.addObservations(f.states[5].t_ns + 1, late5), 0);
  EXPECT_FALSE(w.addObservations(f.states[5].t_ns, asCamera(f.obs[5], 2)).ok()) << "unknown camera";
  EXPECT_TRUE(w.hasTrail(1, late5.front().feature_id));
  // The trails continue in the next keyframes and are optimized with the master's.
  for (size_t k = 6; k < 14; ++k) {
    std::vector<WindowObservation> obs = f.obs[k];
    const auto more = asCamera(f.obs[k], 1);
    obs.insert(obs.end(), more.begin(), more.end());
    ASSERT_TRUE(w.addKeyframe(f.states[k], obs, f.preintegration(k)).ok());
    auto s = w.optimize();
    ASSERT_TRUE(s.ok()) << s.status().message();
    ASSERT_EQ(s->features_per_camera.size(), 2u);
    EXPECT_GT(s->features_per_camera[1], 20) << "keyframe " << k;
    EXPECT_LT(s->reprojection_rms_px, 2.0);
    ASSERT_TRUE(w.marginalize().ok());
  }
}

TEST(WindowSecondaryCamera, MarginalizationDecidedByTheParallaxCamera) {
  // The same window with camera 1's observations moved far between keyframes (large parallax in
  // camera 1 only): counted, it marginalizes the oldest keyframe; with the master camera deciding
  // (5.3.5) the choice is the master-only one.
  const test::SyntheticFlight f(12);
  auto run = [&](bool secondary, int parallax_camera, GaugeKeyframe gauge = GaugeKeyframe::kOldest) {
    SlidingWindowOptions wo;
    wo.gauge.keyframe = gauge;
    wo.window_size = 8;
    wo.keyframe_parallax_px = 1e3;  // the master's parallax never reaches it: drop the second newest
    SlidingWindow w(wo, f.imu_opts, {f.cam, f.cam});
    w.setParallaxCamera(parallax_camera);
    std::vector<Preintegrator> pre;
    for (size_t k = 1; k < 9; ++k) pre.push_back(f.preintegration(k));
    EXPECT_TRUE(w.initialize({f.states.begin(), f.states.begin() + 9}, {f.obs.begin(), f.obs.begin() + 9},
                             std::move(pre), {})
                    .ok());
    std::vector<WindowObservation> obs = f.obs[9];
    if (secondary) {
      for (int k : {8, 9}) {
        auto o1 = asCamera(f.obs[static_cast<size_t>(k)], 1, 1);
        for (auto& o : o1) o.xn.x() += k == 9 ? 5.0 : 0.0;  // 5 normalized units: thousands of px
        if (k == 8) {
          EXPECT_TRUE(w.addObservations(f.states[8].t_ns, o1).ok());
        } else {
          obs.insert(obs.end(), o1.begin(), o1.end());
        }
      }
    }
    EXPECT_TRUE(w.addKeyframe(f.states[9], obs, f.preintegration(9)).ok());
    auto m = w.marginalize();
    EXPECT_TRUE(m.ok());
    return m.ok() && *m;
  };
  EXPECT_FALSE(run(false, -1));
  EXPECT_TRUE(run(true, -1)) << "every camera counts: camera 1's parallax marginalizes the oldest";
  EXPECT_FALSE(run(true, 0)) << "the master camera decides (5.3.5)";
  // With the gauge prior on the initial window's newest keyframe, that keyframe is the second
  // newest at the first marginalization: it is not dropped (its gauge term would be lost), the
  // oldest is marginalized and its prior carries the gauge (docs/backend.md, "The gauge is the
  // first published state").
  EXPECT_TRUE(run(false, -1, GaugeKeyframe::kNewest)) << "the gauge keyframe leaves through the prior";
}

/// Camera 1 (a copy of camera 0) imaging the scene of `late` (f's flight, delay later) at each
/// keyframe, its observations given the time dt_s relative to the keyframes.
struct DelayedCameraOutcome {
  Status status = Status::Ok();
  double rms_px = 0.0;  // whitened residual RMS at the truth, before the solve moves anything
  int cam1_trails = 0;
};
DelayedCameraOutcome runDelayedCamera(const test::SyntheticFlight& f, const test::SyntheticFlight& late, double dt_s,
                                      WindowSolverType solver, bool pose_from_imu) {
  DelayedCameraOutcome out;
  SlidingWindowOptions wo;
  wo.solver = solver;
  wo.max_features = 1000;
  wo.max_iterations = 1;
  wo.observation_pose_from_imu = pose_from_imu;
  SlidingWindow w(wo, f.imu_opts, {f.cam, f.cam});
  std::vector<std::vector<WindowObservation>> obs;
  size_t n_obs = 0;
  for (size_t k = 0; k < 10; ++k) {
    obs.push_back(asCamera(late.obs[k], 1, 1));
    for (auto& o : obs.back()) o.dt_s = dt_s;
    n_obs += obs.back().size();
  }
  std::vector<Preintegrator> pre;
  for (size_t k = 1; k < 10; ++k) pre.push_back(f.preintegration(k));
  out.status = w.initialize(f.truth, obs, std::move(pre), f.landmarks);
  if (!out.status.ok()) return out;
  auto s = w.optimize();
  if (!s.ok()) {
    out.status = s.status();
    return out;
  }
  out.cam1_trails = s->features_per_camera[1];
  // initial_cost = ½ Σ ρ(|r|²) over the reprojections (the IMU factors are exact at the truth).
  out.rms_px = std::sqrt(2.0 * s->initial_cost / static_cast<double>(n_obs));
  return out;
}

TEST(WindowSecondaryCamera, PoseInterpolationTakesObservationsAtTheirOwnTime) {
  // App. F: camera 1 (a copy of camera 0) images the scene 50 ms after each keyframe while the
  // rig rolls and pitches (±0.3 rad). Given their time (dt_s), the window takes camera 1's
  // observations at the pose interpolated between the keyframes: at the true states and
  // landmarks their residuals are the pixel noise (1 px) plus the constant-velocity error of the
  // interpolation. Taken at the keyframes' poses (a camera wrongly assumed synchronized) they are
  // several pixels off. The native solver refuses such observations.
  const double delay_s = 0.05;
  const test::SyntheticFlight f(10, 3, 0.0, 0.3);
  const test::SyntheticFlight late(10, 3, delay_s, 0.3);  // the same scene and motion, imaged 50 ms later
  const DelayedCameraOutcome interp = runDelayedCamera(f, late, delay_s, WindowSolverType::kCeres, false);
  ASSERT_TRUE(interp.status.ok()) << interp.status.message();
  const DelayedCameraOutcome at_keyframes = runDelayedCamera(f, late, 0.0, WindowSolverType::kCeres, false);
  ASSERT_TRUE(at_keyframes.status.ok()) << at_keyframes.status.message();
  std::printf("residual RMS at the truth [px, robust]: pose interpolation %.3f (%d trails), camera 1 taken at the "
              "keyframes %.3f (%d)\n",
              interp.rms_px, interp.cam1_trails, at_keyframes.rms_px, at_keyframes.cam1_trails);
  EXPECT_GT(interp.cam1_trails, 100);
  EXPECT_LT(interp.rms_px, 1.3);
  EXPECT_GT(at_keyframes.rms_px, 1.6 * interp.rms_px);  // measured 2.07x (robust: the Cauchy loss bends)
  const DelayedCameraOutcome native = runDelayedCamera(f, late, delay_s, WindowSolverType::kNative, false);
  EXPECT_FALSE(native.status.ok());
  EXPECT_NE(native.status.message().find("solver: ceres"), std::string::npos) << native.status.message();
}

TEST(WindowSecondaryCamera, ImuPropagationTakesObservationsAtTheirOwnTime) {
  // multicamera.interpolation: imu — the same camera 50 ms late (and, second case, 50 ms early),
  // each observation at its keyframe's true state propagated with the IMU samples across the gap:
  // at the truth the residuals are the pixel noise alone (synchronized: RMS of the same robust
  // cost), below the pose interpolation's constant-velocity error, on both solvers alike. The
  // window's newest (late) or oldest (early) keyframe has no samples across the gap and falls back
  // to the pose extrapolation.
  const double delay_s = 0.05;
  const test::SyntheticFlight f(10, 3, 0.0, 0.3);
  const test::SyntheticFlight late(10, 3, delay_s, 0.3);
  const test::SyntheticFlight early(10, 3, -delay_s, 0.3);
  const DelayedCameraOutcome synced = runDelayedCamera(f, f, 0.0, WindowSolverType::kCeres, true);
  ASSERT_TRUE(synced.status.ok()) << synced.status.message();
  const DelayedCameraOutcome interp = runDelayedCamera(f, late, delay_s, WindowSolverType::kCeres, false);
  ASSERT_TRUE(interp.status.ok()) << interp.status.message();
  for (const double dt : {delay_s, -delay_s}) {
    const test::SyntheticFlight& shifted = dt > 0.0 ? late : early;
    const DelayedCameraOutcome ceres = runDelayedCamera(f, shifted, dt, WindowSolverType::kCeres, true);
    ASSERT_TRUE(ceres.status.ok()) << ceres.status.message();
    const DelayedCameraOutcome native = runDelayedCamera(f, shifted, dt, WindowSolverType::kNative, true);
    ASSERT_TRUE(native.status.ok()) << native.status.message();
    std::printf("dt %+.2f s: residual RMS at the truth [px, robust]: IMU propagation %.3f (native %.3f, %d trails), "
                "synchronized %.3f, pose interpolation (late) %.3f\n",
                dt, ceres.rms_px, native.rms_px, ceres.cam1_trails, synced.rms_px, interp.rms_px);
    EXPECT_GT(ceres.cam1_trails, 100);
    EXPECT_LT(ceres.rms_px, 1.1 * synced.rms_px);
    EXPECT_NEAR(native.rms_px, ceres.rms_px, 1e-6 * ceres.rms_px);
    if (dt > 0.0) {
      EXPECT_LT(ceres.rms_px, interp.rms_px);
    }
  }
}

}  // namespace
}  // namespace msvio
