// A secondary camera's observations added to keyframes already in the window
// (SlidingWindow::addObservations, thesis 5.3.2) and the master-camera parallax of the two-way
// marginalization (setParallaxCamera, 5.3.5). The second camera is a copy of the first (same
// calibration), its observations the first camera's relabelled, so its trails are known exactly.
#include <gtest/gtest.h>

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
  auto run = [&](bool secondary, int parallax_camera) {
    SlidingWindowOptions wo;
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
}

}  // namespace
}  // namespace msvio
