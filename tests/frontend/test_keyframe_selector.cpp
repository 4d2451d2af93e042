// Keyframe selection (3.1.2, Fig. 3.2): the keyframe rate follows the target rate for several
// camera rates; the parallax and lost-track triggers; bad input.

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "msvio/frontend/keyframe_selector.h"

namespace msvio {
namespace {

/// A frame with features 0..n-1 at x = shift (normalized plane), y = id * 0.01.
FeatureFrame frame(Timestamp t_ns, int n, double shift = 0.0, int first_id = 0) {
  FeatureFrame f;
  f.t_ns = t_ns;
  for (int i = 0; i < n; ++i) {
    FeatureObservation o;
    o.id = first_id + i;
    o.xn = Eigen::Vector2d(shift, 0.01 * i);
    f.features.push_back(o);
  }
  return f;
}

/// Keyframe count over `seconds` of a camera at `camera_hz` (optionally jittered).
int countKeyframes(double camera_hz, double target_hz, double seconds, Timestamp jitter_ns = 0) {
  KeyframeOptions o;
  o.target_rate_hz = target_hz;
  auto sel = KeyframeSelector::create(o, 458.0);
  EXPECT_TRUE(sel.ok());
  int n = 0;
  const int frames = static_cast<int>(seconds * camera_hz);
  for (int k = 0; k < frames; ++k) {
    const Timestamp j = (k % 3 == 1) ? jitter_ns : ((k % 3 == 2) ? -jitter_ns : 0);
    const auto d = sel->decide(frame(fromSec(k / camera_hz) + j, 100));
    EXPECT_TRUE(d.ok());
    if (d.ok() && d->is_keyframe) {
      ++n;
      EXPECT_TRUE(d->reason == KeyframeReason::kTime || d->reason == KeyframeReason::kFirst) << toString(d->reason);
    }
  }
  return n;
}

TEST(KeyframeSelector, HoldsTheTargetRate) {
  // 10 s at 10 Hz -> 100 keyframes, whatever the camera rate, including non-multiples.
  EXPECT_EQ(countKeyframes(20.0, 10.0, 10.0), 100);
  EXPECT_EQ(countKeyframes(50.0, 10.0, 10.0), 100);
  EXPECT_EQ(countKeyframes(30.0, 10.0, 10.0), 100);
  EXPECT_NEAR(countKeyframes(25.0, 10.0, 10.0), 100, 1);
  EXPECT_NEAR(countKeyframes(20.0, 10.0, 10.0, 3'000'000), 100, 1);  // ±3 ms time stamp jitter
  // A camera slower than the target: every frame.
  EXPECT_EQ(countKeyframes(5.0, 10.0, 10.0), 50);
}

TEST(KeyframeSelector, EveryOtherFrameAt20Hz) {
  auto sel = KeyframeSelector::create(KeyframeOptions(), 458.0);
  ASSERT_TRUE(sel.ok());
  for (int k = 0; k < 40; ++k) {
    const auto d = sel->decide(frame(k * 50'000'000LL, 100));
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d->is_keyframe, k % 2 == 0) << "frame " << k;
  }
}

TEST(KeyframeSelector, ParallaxAndLostTracksTriggerEarly) {
  KeyframeOptions o;
  o.target_rate_hz = 2.0;  // 0.5 s interval; early triggers after >= 0.25 s
  o.parallax_trigger_px = 30.0;
  auto sel = KeyframeSelector::create(o, 458.0);
  ASSERT_TRUE(sel.ok());
  ASSERT_TRUE(sel->decide(frame(0, 100))->is_keyframe);
  // Large parallax before the minimum interval: no keyframe yet.
  auto d = sel->decide(frame(100'000'000, 100, 40.0 / 458.0));
  ASSERT_TRUE(d.ok());
  EXPECT_FALSE(d->is_keyframe);
  EXPECT_NEAR(d->median_parallax_px, 40.0, 1e-9);
  EXPECT_EQ(d->shared_features, 100);
  // After it: parallax triggers.
  d = sel->decide(frame(300'000'000, 100, 40.0 / 458.0));
  EXPECT_TRUE(d->is_keyframe);
  EXPECT_EQ(d->reason, KeyframeReason::kParallax);
  // Below the parallax trigger and with tracks kept: wait for the schedule.
  d = sel->decide(frame(600'000'000, 100, 50.0 / 458.0));
  EXPECT_FALSE(d->is_keyframe);
  EXPECT_NEAR(d->median_parallax_px, 10.0, 1e-6);
  // Most of the last keyframe's features lost: low-track trigger.
  d = sel->decide(frame(700'000'000, 100, 50.0 / 458.0, 60));  // only ids 60..99 shared
  EXPECT_TRUE(d->is_keyframe);
  EXPECT_EQ(d->reason, KeyframeReason::kLowTracks);
  EXPECT_EQ(d->shared_features, 40);
}

TEST(KeyframeSelector, RotationIsRemovedFromParallax) {
  KeyframeOptions o;
  o.target_rate_hz = 2.0;
  auto sel = KeyframeSelector::create(o, 458.0);
  ASSERT_TRUE(sel.ok());
  ASSERT_TRUE(sel->decide(frame(0, 50))->is_keyframe);
  // The camera only rotated about y by 0.1 rad: features moved by ~tan(0.1) on the plane.
  const Eigen::Matrix3d R_ckf_c = Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitY()).toRotationMatrix();
  FeatureFrame f = frame(300'000'000, 50);
  for (auto& ob : f.features) {
    const Eigen::Vector3d v = R_ckf_c.transpose() * Eigen::Vector3d(ob.xn.x(), ob.xn.y(), 1.0);
    ob.xn = v.head<2>() / v.z();
  }
  const auto raw = KeyframeSelector::create(o, 458.0);
  auto sel2 = *raw;
  ASSERT_TRUE(sel2.decide(frame(0, 50))->is_keyframe);
  const auto d_raw = sel2.decide(f);
  EXPECT_GT(d_raw->median_parallax_px, 40.0);
  EXPECT_TRUE(d_raw->is_keyframe);
  const auto d = sel->decide(f, R_ckf_c);
  EXPECT_LT(d->median_parallax_px, 1e-6);
  EXPECT_FALSE(d->is_keyframe);
}

TEST(KeyframeSelector, GapRestartsTheScheduleAndBadInputFails) {
  auto sel = KeyframeSelector::create(KeyframeOptions(), 458.0);
  ASSERT_TRUE(sel.ok());
  ASSERT_TRUE(sel->decide(frame(0, 100))->is_keyframe);
  EXPECT_FALSE(sel->decide(frame(50'000'000, 100))->is_keyframe);
  // A 2 s gap: one keyframe, then the normal cadence (no burst of catch-up keyframes).
  EXPECT_TRUE(sel->decide(frame(2'050'000'000, 100))->is_keyframe);
  EXPECT_FALSE(sel->decide(frame(2'100'000'000, 100))->is_keyframe);
  EXPECT_TRUE(sel->decide(frame(2'150'000'000, 100))->is_keyframe);
  EXPECT_FALSE(sel->decide(frame(2'150'000'000, 100)).ok());  // not after the previous frame
  EXPECT_FALSE(KeyframeSelector::create(KeyframeOptions(), 0.0).ok());
  KeyframeOptions bad;
  bad.target_rate_hz = 0.0;
  const auto r = KeyframeSelector::create(bad, 458.0);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("target_rate_hz"), std::string::npos);
  sel->reset();
  EXPECT_EQ(sel->decide(frame(100, 100))->reason, KeyframeReason::kFirst);
}

}  // namespace
}  // namespace msvio
