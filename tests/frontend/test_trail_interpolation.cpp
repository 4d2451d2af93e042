// Image-plane feature-trail interpolation (5.2.1, eqs. 5.4-5.5) and the pseudo-keyframe assembly
// of the secondary cameras at master keyframes (5.3.1, Fig. 5.6): linear interpolation is exact for
// constant image-plane velocity, quadratic for constant acceleration; brackets, gaps, waiting.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <random>

#include "msvio/frontend/pseudo_keyframes.h"
#include "msvio/frontend/trail_interpolation.h"

namespace msvio {
namespace {

constexpr Timestamp kT0 = 1'600'000'000'000'000'000;  // a realistic epoch: the weights must not lose digits

Eigen::Vector2d linearMotion(double s) { return Eigen::Vector2d(0.1 + 0.8 * s, -0.2 - 0.3 * s); }
Eigen::Vector2d quadraticMotion(double s) {
  return Eigen::Vector2d(0.1 + 0.8 * s - 2.5 * s * s, -0.2 - 0.3 * s + 1.7 * s * s);
}

TEST(TrailInterpolation, LinearExactForConstantImageVelocity) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const Timestamp tj = kT0 + static_cast<Timestamp>(u(rng) * 1e8);
    const Timestamp tj1 = tj + 20'000'000 + static_cast<Timestamp>(u(rng) * 60e6);
    const Timestamp t = tj + static_cast<Timestamp>(u(rng) * static_cast<double>(tj1 - tj));
    auto s = [&](Timestamp x) { return toSec(x - kT0); };
    const Eigen::Vector2d h = interpolateTrailLinear(t, tj, linearMotion(s(tj)), tj1, linearMotion(s(tj1)));
    EXPECT_LT((h - linearMotion(s(t))).norm(), 1e-12);
    const Eigen::Vector2d w = linearTrailWeights(t, tj, tj1);
    EXPECT_NEAR(w.sum(), 1.0, 1e-14);
  }
  // At the bracket ends the interpolant is the observation.
  EXPECT_NEAR(linearTrailWeights(kT0, kT0, kT0 + 50'000'000)[0], 1.0, 1e-15);
  EXPECT_NEAR(linearTrailWeights(kT0 + 50'000'000, kT0, kT0 + 50'000'000)[1], 1.0, 1e-15);
}

TEST(TrailInterpolation, QuadraticExactForConstantImageAcceleration) {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double worst_linear = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    const Timestamp tjm1 = kT0 + static_cast<Timestamp>(u(rng) * 1e8);
    const Timestamp tj = tjm1 + 30'000'000 + static_cast<Timestamp>(u(rng) * 50e6);
    const Timestamp tj1 = tj + 30'000'000 + static_cast<Timestamp>(u(rng) * 50e6);
    const Timestamp t = tj + static_cast<Timestamp>(u(rng) * static_cast<double>(tj1 - tj));
    auto s = [&](Timestamp x) { return toSec(x - kT0); };
    const Eigen::Vector2d truth = quadraticMotion(s(t));
    const Eigen::Vector2d h = interpolateTrailQuadratic(t, tjm1, quadraticMotion(s(tjm1)), tj,
                                                        quadraticMotion(s(tj)), tj1, quadraticMotion(s(tj1)));
    EXPECT_LT((h - truth).norm(), 1e-12);
    EXPECT_NEAR(quadraticTrailWeights(t, tjm1, tj, tj1).sum(), 1.0, 1e-13);
    const Eigen::Vector2d hl =
        interpolateTrailLinear(t, tj, quadraticMotion(s(tj)), tj1, quadraticMotion(s(tj1)));
    worst_linear = std::max(worst_linear, (hl - truth).norm());
  }
  // Linear interpolation is not exact under acceleration: the test motion discriminates.
  EXPECT_GT(worst_linear, 1e-4);
}

/// A secondary frame of camera 1 at t with tracks `ids`, each moving with `motion` (offset by id).
template <class Motion>
FeatureFrame frameAt(Timestamp t, std::vector<int64_t> ids, Motion motion) {
  FeatureFrame f;
  f.t_ns = t;
  f.cam_id = 1;
  for (const int64_t id : ids) {
    FeatureObservation o;
    o.id = id;
    o.age = 1;
    o.xn = motion(toSec(t - kT0)) + Eigen::Vector2d(0.01 * static_cast<double>(id), 0.0);
    o.px = 100.0 * o.xn;
    f.features.push_back(o);
  }
  return f;
}

TEST(PseudoKeyframes, AsynchronousQuadraticAtMasterKeyframes) {
  // Secondary camera at 15 Hz, phase 13 ms; master keyframes at 10 Hz. Every pseudo-keyframe is
  // made once its bracketing frame arrives, exact for constant image acceleration.
  MultiCameraOptions opt;
  opt.mode = MultiCameraMode::kAsynchronous;
  opt.interpolation = TrailInterpolation::kQuadratic;
  PseudoKeyframeAssembler as(opt, {1});
  const Timestamp period = 66'666'667, phase = 13'000'000;
  int made = 0;
  Timestamp next_frame = kT0 + phase;
  for (Timestamp kf = kT0 + 100'000'000; kf < kT0 + 1'000'000'000; kf += 100'000'000) {
    // Stream order: the secondary frames up to the keyframe, then the keyframe.
    while (next_frame <= kf) {
      as.addFrame(frameAt(next_frame, {3, 5, 7}, quadraticMotion));
      next_frame += period;
    }
    as.addKeyframe(kf);
    EXPECT_TRUE(as.takeReady().empty()) << "no frame after the keyframe yet: nothing is extrapolated";
    EXPECT_FALSE(as.awaits(kf)) << "asynchronous cameras never hold a keyframe";
    as.addFrame(frameAt(next_frame, {3, 5, 7}, quadraticMotion));
    next_frame += period;
    const auto ready = as.takeReady();
    ASSERT_EQ(ready.size(), 1u);
    EXPECT_EQ(ready[0].t_ns, kf);
    EXPECT_EQ(ready[0].cam_id, 1);
    ASSERT_EQ(ready[0].features.size(), 3u);
    for (const auto& o : ready[0].features) {
      const Eigen::Vector2d truth =
          quadraticMotion(toSec(kf - kT0)) + Eigen::Vector2d(0.01 * static_cast<double>(o.id), 0.0);
      EXPECT_LT((o.xn - truth).norm(), 1e-11) << "keyframe " << kf << " track " << o.id;
    }
    ++made;
    EXPECT_LE(as.bufferedFrames(0), 4u);
  }
  EXPECT_EQ(made, 9);
}

TEST(PseudoKeyframes, LinearAndPartialTracks) {
  MultiCameraOptions opt;
  opt.mode = MultiCameraMode::kAsynchronous;
  opt.interpolation = TrailInterpolation::kQuadratic;
  PseudoKeyframeAssembler as(opt, {1});
  // Track 2 is new in τ_j (linear), track 9 ends in τ_j (no interpolant), track 4 spans all three.
  as.addFrame(frameAt(kT0, {4, 9}, linearMotion));
  as.addFrame(frameAt(kT0 + 50'000'000, {2, 4, 9}, linearMotion));
  as.addKeyframe(kT0 + 70'000'000);
  as.addFrame(frameAt(kT0 + 100'000'000, {2, 4}, linearMotion));
  const auto ready = as.takeReady();
  ASSERT_EQ(ready.size(), 1u);
  ASSERT_EQ(ready[0].features.size(), 2u);
  EXPECT_EQ(ready[0].features[0].id, 2);
  EXPECT_EQ(ready[0].features[1].id, 4);
  for (const auto& o : ready[0].features) {
    const Eigen::Vector2d truth = linearMotion(0.07) + Eigen::Vector2d(0.01 * static_cast<double>(o.id), 0.0);
    EXPECT_LT((o.xn - truth).norm(), 1e-12);
  }
}

TEST(PseudoKeyframes, GapsAndOldKeyframesGiveNothing) {
  MultiCameraOptions opt;
  opt.mode = MultiCameraMode::kAsynchronous;
  opt.max_frame_gap_s = 0.1;
  PseudoKeyframeAssembler as(opt, {1});
  as.addFrame(frameAt(kT0 + 100'000'000, {1}, linearMotion));
  as.addKeyframe(kT0 + 50'000'000);  // before every frame: never bracketed
  as.addKeyframe(kT0 + 150'000'000);
  as.addFrame(frameAt(kT0 + 300'000'000, {1}, linearMotion));  // 200 ms gap > 100 ms: frames were lost
  EXPECT_TRUE(as.takeReady().empty());
  as.addKeyframe(kT0 + 320'000'000);
  as.addFrame(frameAt(kT0 + 350'000'000, {1}, linearMotion));
  const auto ready = as.takeReady();
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_EQ(ready[0].t_ns, kT0 + 320'000'000);
}

TEST(PseudoKeyframes, SynchronizedTakesTheSameInstantAndAwaitsIt) {
  MultiCameraOptions opt;
  opt.mode = MultiCameraMode::kSynchronized;
  PseudoKeyframeAssembler as(opt, {1, 2});
  as.addKeyframe(kT0);
  EXPECT_TRUE(as.awaits(kT0));
  FeatureFrame f1 = frameAt(kT0 + 200'000, {1, 2}, linearMotion);  // 0.2 ms apart: the same instant
  as.addFrame(f1);
  EXPECT_TRUE(as.awaits(kT0)) << "camera 2 has not delivered";
  FeatureFrame f2 = frameAt(kT0 + 5'000'000, {8}, linearMotion);  // 5 ms later: another instant
  f2.cam_id = 2;
  as.addFrame(f2);
  EXPECT_FALSE(as.awaits(kT0));
  const auto ready = as.takeReady();
  ASSERT_EQ(ready.size(), 1u) << "camera 2 has no frame of that instant";
  EXPECT_EQ(ready[0].cam_id, 1);
  EXPECT_EQ(ready[0].t_ns, kT0);
  ASSERT_EQ(ready[0].features.size(), 2u);
  EXPECT_EQ(ready[0].features[1].xn, f1.features[1].xn);
}

}  // namespace
}  // namespace msvio
