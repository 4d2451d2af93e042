// Image-plane feature-trail interpolation (5.2.1, eqs. 5.4-5.5) and the pseudo-keyframe assembly
// of the secondary cameras at master keyframes (5.3.1, Fig. 5.6): linear interpolation is exact for
// constant image-plane velocity, quadratic for constant acceleration; brackets, gaps, waiting.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "msvio/core/so3.h"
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

// The toy example of thesis 5.2.2 (eqs. 5.6-5.13): a camera at 45 Hz over a grid of 49 features,
// keyframes every 0.1 s; feature observations predicted at t = 0.05 s and 0.43 s by the pose
// interpolation of App. F (p linear, R = R_0 Exp(s Log(R_0^T R_1)) between the two keyframes; the
// features' true positions, i.e. exact triangulation) and by linear (5.4) / quadratic (5.5)
// image-plane trail interpolation of the 45 Hz frames around t. Reproduces the ranking of
// Figs. 5.3-5.4: quadratic < linear < pose interpolation; prints the error distributions.
struct ToyExample {
  Eigen::Matrix3d R_bc;
  Eigen::Vector3d p_bc{0.0615, 0.015, -0.093};  // (5.6)
  std::vector<Eigen::Vector3d> features;
  double fx = 458.0;  // EuRoC-like pinhole (the thesis does not list the intrinsics)

  ToyExample() {
    // (5.7)-(5.9): roll, pitch, yaw of the camera in the body frame (Z-Y-X)
    R_bc = rotZ(-1.611) * Eigen::AngleAxisd(0.016, Eigen::Vector3d::UnitY()).toRotationMatrix() *
           Eigen::AngleAxisd(3.064, Eigen::Vector3d::UnitX()).toRotationMatrix();
    std::mt19937_64 rng(55);
    std::normal_distribution<double> height(0.5, 0.3);
    for (int i = 0; i < 7; ++i) {
      for (int j = 0; j < 7; ++j) features.emplace_back(-1.5 + 0.5 * i, -1.5 + 0.5 * j, height(rng));
    }
  }
  static Eigen::Vector3d p_wb(double t) {  // (5.10)
    return Eigen::Vector3d(std::cos(2 * M_PI * t / 1.5), std::sin(2 * M_PI * t / 1.5), t + 3.0);
  }
  static Eigen::Matrix3d R_wb(double t) {  // (5.11)-(5.13)
    return rotZ(M_PI / 2 + std::sin(2 * M_PI * t / 1.5)) *
           Eigen::AngleAxisd(0.1 * std::sin(2 * M_PI * t / 0.3), Eigen::Vector3d::UnitY()).toRotationMatrix();
  }
  /// Normalized-plane observation of feature l from body pose (R, p).
  Eigen::Vector2d project(const Eigen::Matrix3d& R, const Eigen::Vector3d& p,
                          const Eigen::Vector3d& l) const {
    const Eigen::Vector3d pc = R_bc.transpose() * (R.transpose() * (l - p) - p_bc);
    return pc.head<2>() / pc.z();
  }
  Eigen::Vector2d project(double t, const Eigen::Vector3d& l) const { return project(R_wb(t), p_wb(t), l); }
};

TEST(TrailInterpolation, ThesisToyExampleRanking) {
  const ToyExample toy;
  const Timestamp frame_ns = 22'222'222;  // 45 Hz
  auto sec = [](Timestamp x) { return toSec(x); };
  for (const double t_eval : {0.05, 0.43}) {
    const Timestamp t = fromSec(t_eval);
    const Timestamp j = t / frame_ns;  // τ_j ≤ t < τ_{j+1}
    const Timestamp tj = j * frame_ns, tj1 = (j + 1) * frame_ns, tjm1 = (j - 1) * frame_ns;
    const double k0 = std::floor(t_eval / 0.1 + 1e-9) * 0.1, k1 = k0 + 0.1;
    const double s = (t_eval - k0) / (k1 - k0);
    const Eigen::Matrix3d R0 = ToyExample::R_wb(k0), R1 = ToyExample::R_wb(k1);
    const Eigen::Matrix3d R_interp = R0 * expSO3(s * logSO3(Eigen::Matrix3d(R0.transpose() * R1)));
    const Eigen::Vector3d p_interp = (1 - s) * ToyExample::p_wb(k0) + s * ToyExample::p_wb(k1);
    std::vector<double> e_pose, e_lin, e_quad;
    for (const Eigen::Vector3d& l : toy.features) {
      const Eigen::Vector2d truth = toy.project(t_eval, l);
      e_pose.push_back(toy.fx * (toy.project(R_interp, p_interp, l) - truth).norm());
      e_lin.push_back(
          toy.fx *
          (interpolateTrailLinear(t, tj, toy.project(sec(tj), l), tj1, toy.project(sec(tj1), l)) - truth)
              .norm());
      e_quad.push_back(toy.fx *
                       (interpolateTrailQuadratic(t, tjm1, toy.project(sec(tjm1), l), tj,
                                                  toy.project(sec(tj), l), tj1, toy.project(sec(tj1), l)) -
                        truth)
                           .norm());
    }
    auto median = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      return v[v.size() / 2];
    };
    auto maxOf = [](const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); };
    std::printf(
        "t = %.2f s: projection error [px] median / max: pose interpolation %.3f / %.3f, linear %.4f / %.4f, "
        "quadratic %.5f / %.5f\n",
        t_eval, median(e_pose), maxOf(e_pose), median(e_lin), maxOf(e_lin), median(e_quad), maxOf(e_quad));
    EXPECT_LT(median(e_quad), median(e_lin));
    EXPECT_LT(median(e_lin), median(e_pose));
    EXPECT_LT(maxOf(e_quad), maxOf(e_lin));
  }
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

TEST(PseudoKeyframes, PoseInterpolationTakesTheNearerFrameAsItIs) {
  // App. F: no image-plane interpolation — of the bracket the frame nearer the keyframe, its
  // observations unchanged, stamped with their own time (the window interpolates the pose there).
  MultiCameraOptions opt;
  opt.mode = MultiCameraMode::kAsynchronous;
  opt.interpolation = TrailInterpolation::kPose;
  PseudoKeyframeAssembler as(opt, {1});
  as.addFrame(frameAt(kT0, {4, 9}, linearMotion));
  as.addFrame(frameAt(kT0 + 50'000'000, {2, 4, 9}, linearMotion));
  as.addKeyframe(kT0 + 70'000'000);
  EXPECT_TRUE(as.takeReady().empty()) << "the bracket is not complete: τ_{j+1} may be nearer";
  as.addFrame(frameAt(kT0 + 100'000'000, {2, 4}, linearMotion));
  as.addKeyframe(kT0 + 130'000'000);
  as.addFrame(frameAt(kT0 + 150'000'000, {4}, linearMotion));
  const auto ready = as.takeReady();
  ASSERT_EQ(ready.size(), 2u);
  // 70 ms: 50 ms is 20 ms away, 100 ms 30 ms: the frame at 50 ms, all three of its tracks.
  EXPECT_EQ(ready[0].t_ns, kT0 + 70'000'000);
  ASSERT_TRUE(ready[0].observed_ns.has_value());
  EXPECT_EQ(*ready[0].observed_ns, kT0 + 50'000'000);
  ASSERT_EQ(ready[0].features.size(), 3u);
  for (const auto& o : ready[0].features) {
    const Eigen::Vector2d at_frame = linearMotion(0.05) + Eigen::Vector2d(0.01 * static_cast<double>(o.id), 0.0);
    EXPECT_LT((o.xn - at_frame).norm(), 1e-12);
  }
  // 130 ms: 150 ms is 20 ms away, 100 ms 30 ms: the later frame.
  EXPECT_EQ(ready[1].t_ns, kT0 + 130'000'000);
  ASSERT_TRUE(ready[1].observed_ns.has_value());
  EXPECT_EQ(*ready[1].observed_ns, kT0 + 150'000'000);
  ASSERT_EQ(ready[1].features.size(), 1u);
  // A frame at the keyframe's instant is exact: no time of its own.
  as.addKeyframe(kT0 + 150'000'000);
  const auto exact = as.takeReady();
  ASSERT_EQ(exact.size(), 1u);
  EXPECT_FALSE(exact[0].observed_ns.has_value());
}

Eigen::Vector2d cubicMotion(double s) {
  return quadraticMotion(s) + Eigen::Vector2d(9.0 * s * s * s, -6.0 * s * s * s);
}

TEST(PseudoKeyframes, InterpolationNoiseIsTheNextOrdersCorrection) {
  // multicamera.interpolation_noise: the estimated error of an interpolated observation is its
  // distance to the next higher-order interpolant through one more frame — exact when the motion
  // is of that order: linear under constant acceleration, quadratic under constant jerk; zero
  // when the interpolant is already exact.
  auto pseudo = [](TrailInterpolation interpolation, Eigen::Vector2d (*motion)(double)) {
    MultiCameraOptions opt;
    opt.mode = MultiCameraMode::kAsynchronous;
    opt.interpolation = interpolation;
    opt.interpolation_noise = true;
    PseudoKeyframeAssembler as(opt, {1});
    for (int k = 0; k < 3; ++k) as.addFrame(frameAt(kT0 + k * 66'666'667, {4}, motion));
    as.addKeyframe(kT0 + 160'000'000);
    as.addFrame(frameAt(kT0 + 3 * 66'666'667, {4}, motion));
    const auto ready = as.takeReady();
    EXPECT_EQ(ready.size(), 1u);
    return ready.empty() || ready[0].features.empty() ? FeatureObservation() : ready[0].features[0];
  };
  const double t = 0.16;
  const Eigen::Vector2d offset(0.04, 0.0);  // track 4's offset in frameAt
  const FeatureObservation lin = pseudo(TrailInterpolation::kLinear, quadraticMotion);
  EXPECT_NEAR(lin.interpolation_error_xn, (lin.xn - quadraticMotion(t) - offset).norm(), 1e-12);
  EXPECT_GT(lin.interpolation_error_xn, 1e-3);
  const FeatureObservation quad = pseudo(TrailInterpolation::kQuadratic, cubicMotion);
  EXPECT_NEAR(quad.interpolation_error_xn, (quad.xn - cubicMotion(t) - offset).norm(), 1e-12);
  EXPECT_GT(quad.interpolation_error_xn, 1e-5);
  EXPECT_LT(pseudo(TrailInterpolation::kQuadratic, quadraticMotion).interpolation_error_xn, 1e-12);
  EXPECT_LT(pseudo(TrailInterpolation::kLinear, linearMotion).interpolation_error_xn, 1e-12);
  // Off by default: no estimate.
  MultiCameraOptions off;
  EXPECT_FALSE(off.interpolation_noise);
}

TEST(PseudoKeyframes, DerotationMakesARotatingCameraExact) {
  // multicamera.derotate: a camera turning fast and non-polynomially (0.6 rad · sin(12 t) about a
  // skew axis, up to 7 rad/s) looks at points at infinity, so its image motion is rotation alone.
  // Rotated with the true camera rotation to the keyframe's orientation before interpolating, the
  // linear and quadratic pseudo-observations are the true projections at the keyframe time; plain
  // interpolation misses them by pixels.
  const Eigen::Vector3d axis = Eigen::Vector3d(0.3, 1.0, 0.2).normalized();
  auto R_wc = [&](Timestamp t) { return Eigen::Matrix3d(expSO3(Eigen::Vector3d(axis * 0.6 * std::sin(12.0 * toSec(t - kT0))))); };
  std::vector<Eigen::Vector3d> dirs;  // world directions of the points, in front of the camera
  for (int i = 0; i < 6; ++i) dirs.push_back(Eigen::Vector3d(0.1 * i - 0.25, 0.05 * i - 0.1, 1.0).normalized());
  auto project = [&](Timestamp t, size_t i) {
    const Eigen::Vector3d d = R_wc(t).transpose() * dirs[i];
    return Eigen::Vector2d(d.x() / d.z(), d.y() / d.z());
  };
  auto frame = [&](Timestamp t) {
    FeatureFrame f;
    f.t_ns = t;
    f.cam_id = 1;
    for (size_t i = 0; i < dirs.size(); ++i) {
      FeatureObservation o;
      o.id = static_cast<int64_t>(i);
      o.xn = project(t, i);
      f.features.push_back(o);
    }
    return f;
  };
  const PseudoKeyframeAssembler::CameraRotation rotation = [&](int, Timestamp from, Timestamp to) {
    return std::optional<Eigen::Quaterniond>(Eigen::Quaterniond(R_wc(to).transpose() * R_wc(from)));
  };
  const Timestamp period = 66'666'667;  // 15 Hz
  for (const TrailInterpolation interp : {TrailInterpolation::kLinear, TrailInterpolation::kQuadratic}) {
    double worst_plain = 0.0, worst_derotated = 0.0;
    for (const bool derotate : {false, true}) {
      MultiCameraOptions opt;
      opt.mode = MultiCameraMode::kAsynchronous;
      opt.interpolation = interp;
      opt.derotate = derotate;
      PseudoKeyframeAssembler as(opt, {1});
      as.setCameraRotation(rotation);
      for (int j = 0; j < 12; ++j) {
        as.addFrame(frame(kT0 + j * period));
        if (j >= 2) as.addKeyframe(kT0 + j * period + 23'000'000);  // between frames j and j + 1
      }
      for (const FeatureFrame& f : as.takeReady()) {
        ASSERT_EQ(f.features.size(), dirs.size());
        for (const FeatureObservation& o : f.features) {
          const double e = (o.xn - project(f.t_ns, static_cast<size_t>(o.id))).norm();
          (derotate ? worst_derotated : worst_plain) = std::max(derotate ? worst_derotated : worst_plain, e);
        }
      }
    }
    std::printf("%s: largest error [normalized plane] plain %.2e, derotated %.2e\n",
                interp == TrailInterpolation::kLinear ? "linear" : "quadratic", worst_plain, worst_derotated);
    EXPECT_LT(worst_derotated, 1e-9);
    EXPECT_GT(worst_plain, 5e-3);  // several pixels at f = 460 px
  }
  // No rotation known for frames after 0.3 s (no IMU there): those pseudo-keyframes fall back to
  // plain interpolation, and are counted.
  MultiCameraOptions opt;
  opt.mode = MultiCameraMode::kAsynchronous;
  opt.interpolation = TrailInterpolation::kLinear;
  PseudoKeyframeAssembler as(opt, {1});
  as.setCameraRotation([&](int cam, Timestamp from, Timestamp to) {
    return std::max(from, to) > kT0 + 300'000'000 ? std::nullopt : rotation(cam, from, to);
  });
  for (int j = 0; j < 12; ++j) {
    as.addFrame(frame(kT0 + j * period));
    if (j >= 2) as.addKeyframe(kT0 + j * period + 23'000'000);
  }
  EXPECT_EQ(as.takeReady().size(), 9u);
  EXPECT_EQ(as.notDerotated(), 7u);  // keyframes j = 4..10: frame j + 1 is past 0.3 s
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

namespace msvio {
namespace {

TEST(PseudoKeyframes, TheClockCameraMakesNoPseudoKeyframe) {
  // Hand-over (MultiCameraOptions::handover): every camera is in the assembler; the one whose
  // keyframe it is (clock_cam) is neither awaited nor interpolated.
  MultiCameraOptions opt;
  opt.mode = MultiCameraMode::kSynchronized;
  PseudoKeyframeAssembler as(opt, {0, 1});
  FeatureFrame f0 = frameAt(kT0, {1}, linearMotion);
  f0.cam_id = 0;
  as.addFrame(f0);
  as.addKeyframe(kT0, 1);
  EXPECT_FALSE(as.awaits(kT0, 1)) << "camera 0 has its frame, camera 1 is the clock";
  EXPECT_TRUE(as.awaits(kT0, 0)) << "camera 1 has not delivered";
  as.addFrame(frameAt(kT0, {5}, linearMotion));  // camera 1's own frame of the instant
  const auto ready = as.takeReady();
  ASSERT_EQ(ready.size(), 1u);
  EXPECT_EQ(ready[0].cam_id, 0);
}

}  // namespace
}  // namespace msvio
