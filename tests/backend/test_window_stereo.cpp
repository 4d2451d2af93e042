// Synchronized stereo in the window (thesis 5.1.1): a trail's observation by the second camera of
// the same keyframe (WindowObservation::landmark_cam) is one more ray of that landmark. At rest —
// every keyframe at the same pose, no parallax over time — the baseline alone fixes the depth:
// the trails are triangulated and optimized to the true depths, which a single camera cannot do.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "msvio/backend/sliding_window.h"
#include "msvio/core/so3.h"

namespace msvio {
namespace {

struct RestingRig {
  CameraCalibration cam0, cam1;
  ImuOptions imu;
  std::vector<NavState> states;
  std::vector<ImuSample> samples;
  std::vector<Eigen::Vector3d> points_w;

  RestingRig() {
    Eigen::Matrix3d R_bc;  // forward-looking cameras (z along body x)
    R_bc.col(0) = Eigen::Vector3d(0, -1, 0);
    R_bc.col(1) = Eigen::Vector3d(0, 0, -1);
    R_bc.col(2) = Eigen::Vector3d(1, 0, 0);
    cam0.T_bc = Pose(Eigen::Quaterniond(R_bc), Eigen::Vector3d(0.05, 0.055, 0.0));
    cam1.T_bc = Pose(Eigen::Quaterniond(R_bc), Eigen::Vector3d(0.05, -0.055, 0.0));  // 11 cm baseline
    imu.gravity_magnitude = 9.81;
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> lateral(-1.0, 1.0), depth(1.5, 6.0);
    for (int i = 0; i < 200; ++i) {
      const double d = depth(rng);
      points_w.emplace_back(d, 0.6 * d * lateral(rng), 0.4 * d * lateral(rng));
    }
    for (int k = 0; k <= 2 * 200 + 1; ++k) {
      ImuSample s;
      s.t_ns = fromSec(k / 200.0);
      s.acc = Eigen::Vector3d(0, 0, 9.81);  // at rest, level
      samples.push_back(s);
    }
    for (int k = 0; k < 5; ++k) {
      NavState x;
      x.t_ns = fromSec(0.1 * k);
      states.push_back(x);
    }
  }
  /// Observations of keyframe k: camera 0's, and (stereo) camera 1's rays of camera 0's trails.
  std::vector<WindowObservation> observations(bool stereo, std::mt19937& rng, double noise_px) const {
    std::normal_distribution<double> n(0.0, noise_px / cam0.fx);
    std::vector<WindowObservation> out;
    for (size_t i = 0; i < points_w.size(); ++i) {
      const Eigen::Vector3d p0 = cam0.T_bc.inverse() * points_w[i];
      const Eigen::Vector3d p1 = cam1.T_bc.inverse() * points_w[i];
      out.push_back({0, static_cast<int64_t>(i), p0.head<2>() / p0.z() + Eigen::Vector2d(n(rng), n(rng))});
      if (!stereo) continue;
      WindowObservation o{1, static_cast<int64_t>(i),
                          p1.head<2>() / p1.z() + Eigen::Vector2d(n(rng), n(rng))};
      o.landmark_cam = 0;
      out.push_back(o);
    }
    return out;
  }
  Preintegrator preintegration(size_t k) const {
    return *Preintegrator::fromBuffer(imu, samples, states[k - 1].t_ns, states[k].t_ns,
                                      Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  }
};

struct DepthErrors {
  int trails = 0;
  double median_rel = 0.0;
};

DepthErrors runAtRest(bool stereo) {
  const RestingRig rig;
  SlidingWindowOptions wo;
  wo.max_features = 1000;
  SlidingWindow w(wo, rig.imu, {rig.cam0, rig.cam1});
  std::mt19937 rng(11);
  std::vector<std::vector<WindowObservation>> obs;
  std::vector<Preintegrator> pre;
  for (size_t k = 0; k < 3; ++k) {
    obs.push_back(rig.observations(stereo, rng, 0.3));
    if (k > 0) pre.push_back(rig.preintegration(k));
  }
  EXPECT_TRUE(w.initialize({rig.states.begin(), rig.states.begin() + 3}, obs, std::move(pre), {}).ok());
  for (size_t k = 3; k < 5; ++k) {
    EXPECT_TRUE(w.addKeyframe(rig.states[k], rig.observations(stereo, rng, 0.3), rig.preintegration(k)).ok());
  }
  auto s = w.optimize();
  EXPECT_TRUE(s.ok()) << s.status().message();
  DepthErrors e;
  std::vector<double> rel;
  for (const auto& [id, p_w] : w.landmarks()) {
    const Eigen::Vector3d& truth = rig.points_w[static_cast<size_t>(id)];
    rel.push_back((p_w - truth).norm() / truth.norm());
  }
  e.trails = static_cast<int>(rel.size());
  if (!rel.empty()) {
    std::nth_element(rel.begin(), rel.begin() + rel.size() / 2, rel.end());
    e.median_rel = rel[rel.size() / 2];
  }
  std::printf("[rest] %s: %d trails in the solve, median landmark error %.2f %% of the range\n",
              stereo ? "stereo" : "mono", e.trails, 100.0 * e.median_rel);
  return e;
}

TEST(WindowStereo, TheBaselineFixesTheDepthAtRest) {
  const DepthErrors stereo = runAtRest(true);
  const DepthErrors mono = runAtRest(false);
  // 0.3 px on a 11 cm baseline at 1.5-6 m: ~1-4 % per ray pair, averaged over 5 keyframes.
  EXPECT_GE(stereo.trails, 190);
  EXPECT_LT(stereo.median_rel, 0.02);
  // Without the second camera's rays the depth along a ray seen from one place is arbitrary.
  EXPECT_TRUE(mono.trails < 20 || mono.median_rel > 0.2) << mono.trails << " " << mono.median_rel;
}

TEST(WindowStereo, CrossCameraRaysNeedTheTrailsOwnObservation) {
  const RestingRig rig;
  SlidingWindow w({}, rig.imu, {rig.cam0, rig.cam1});
  std::mt19937 rng(3);
  std::vector<WindowObservation> k0 = rig.observations(true, rng, 0.0);
  ASSERT_TRUE(w.initialize({rig.states[0], rig.states[1]}, {k0, k0}, {rig.preintegration(1)}, {}).ok());
  // Stereo rays are not trails of their own: camera 1 has none.
  EXPECT_TRUE(w.hasTrail(0, 0));
  EXPECT_FALSE(w.hasTrail(1, 0));
  // Added late: the rays of trails the keyframe observes count once; of a trail it does not, none.
  std::vector<WindowObservation> late;
  for (const auto& o : k0) {
    if (o.landmark_cam == 0) late.push_back(o);
  }
  auto n = w.addObservations(rig.states[1].t_ns, late);
  ASSERT_TRUE(n.ok());
  EXPECT_EQ(*n, 0) << "the keyframe already holds these rays";
  late.front().feature_id = 100000;  // no such trail
  late.resize(1);
  EXPECT_EQ(*w.addObservations(rig.states[1].t_ns, late), 0);
  late.front().landmark_cam = 2;  // no such camera
  EXPECT_FALSE(w.addObservations(rig.states[1].t_ns, late).ok());
}

}  // namespace
}  // namespace msvio
