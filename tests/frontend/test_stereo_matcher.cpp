// StereoMatcher (thesis 5.1.1) on a rendered textured plane: the right image is the left image
// (a real EuRoC cam0 frame, as the plane's texture) re-rendered through the right camera by ray
// casting — any camera model, through Camera::unprojectBearing / project — so the true right pixel
// of every left feature is known. Checks the accuracy against the projection of the known 3-D
// points, the epipolar rejection of a mis-calibrated pair, and the epipolar/depth geometry.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "frontend/frontend_test_data.h"
#include "msvio/core/so3.h"
#include "msvio/frontend/stereo_matcher.h"

namespace msvio {
namespace {

/// EuRoC cam1 (../shared/data/euroc_v101_static/mav0/cam1/sensor.yaml) and both extrinsics.
CameraCalibration eurocCam1Calibration() {
  CameraCalibration c = test::eurocCam0Calibration();
  c.name = "cam1";
  c.fx = 457.587;
  c.fy = 456.134;
  c.cx = 379.999;
  c.cy = 255.238;
  c.distortion_coeffs = {-0.28368365, 0.07451284, -0.00010473, -3.55590700e-05};
  return c;
}
Pose eurocTbs(int cam) {
  Eigen::Matrix4d T;
  if (cam == 0) {
    T << 0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975, 0.999557249008,
        0.0149672133247, 0.025715529948, -0.064676986768, -0.0257744366974, 0.00375618835797, 0.999660727178,
        0.00981073058949, 0, 0, 0, 1;
  } else {
    T << 0.0125552670891, -0.999755099723, 0.0182237714554, -0.0198435579556, 0.999598781151, 0.0130119051815,
        0.0251588363115, 0.0453689425024, -0.0253898008918, 0.0179005838253, 0.999517347078, 0.00786212447038,
        0, 0, 0, 1;
  }
  return Pose::fromMatrix(T);
}

/// A plane n·p = d in the left camera frame (tilted, 1.6-3.5 m deep across the view).
struct Plane {
  Eigen::Vector3d n = Eigen::Vector3d(0.25, -0.1, 1.0).normalized();
  double d = 2.2;
  /// Where the ray o + s·b meets it (s > 0), or nullopt.
  std::optional<Eigen::Vector3d> hit(const Eigen::Vector3d& o, const Eigen::Vector3d& b) const {
    const double den = n.dot(b);
    if (std::abs(den) < 1e-9) return std::nullopt;
    const double s = (d - n.dot(o)) / den;
    if (!(s > 0.0)) return std::nullopt;
    return o + s * b;
  }
};

/// The right camera's view of the plane textured with the left image (ray cast per pixel, bilinear
/// sampling of the left image where the plane point projects into it).
cv::Mat renderRight(const cv::Mat& left_img, const Camera& left, const Camera& right, const Pose& T_lr,
                    const Plane& plane) {
  cv::Mat map_x(right.height(), right.width(), CV_32F, cv::Scalar(-1)), map_y = map_x.clone();
  for (int v = 0; v < right.height(); ++v) {
    for (int u = 0; u < right.width(); ++u) {
      const auto b = right.unprojectBearing(Eigen::Vector2d(u, v));
      if (!b) continue;
      const auto p_l = plane.hit(T_lr.p, T_lr.q * *b);
      if (!p_l) continue;
      const auto px = left.project(*p_l);
      if (!px) continue;
      map_x.at<float>(v, u) = static_cast<float>(px->x());
      map_y.at<float>(v, u) = static_cast<float>(px->y());
    }
  }
  cv::Mat out;
  cv::remap(left_img, out, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  return out;
}

/// Left features: Shi-Tomasi corners of the left image, with their undistorted normalized points.
FeatureFrame leftFeatures(const cv::Mat& img, const Camera& cam) {
  std::vector<cv::Point2f> corners;
  cv::goodFeaturesToTrack(img, corners, 200, 0.01, 20, cv::noArray(), 5);
  FeatureFrame f;
  f.t_ns = 1'000'000'000;
  f.cam_id = 0;
  for (const auto& c : corners) {
    const Eigen::Vector2d px(c.x, c.y);
    const auto xn = cam.pixelToNormalized(px);
    if (!xn) continue;
    FeatureObservation o;
    o.id = static_cast<int64_t>(f.features.size());
    o.age = 3;
    o.px = px;
    o.xn = *xn;
    f.features.push_back(o);
  }
  return f;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(q * static_cast<double>(v.size() - 1))];
}

struct Rig {
  CameraCalibration left, right;
};

Rig eurocRig() {
  Rig r{test::eurocCam0Calibration(), eurocCam1Calibration()};
  r.left.T_bc = eurocTbs(0);
  r.right.T_bc = eurocTbs(1);
  return r;
}

/// An equidistant (fisheye) pair with a 12 cm baseline and 2 deg toe-in: a second camera model.
Rig fisheyeRig() {
  Rig r;
  r.left.width = r.right.width = 640;
  r.left.height = r.right.height = 480;
  for (CameraCalibration* c : {&r.left, &r.right}) {
    c->fx = c->fy = 330.0;
    c->cx = 320.0;
    c->cy = 240.0;
    c->distortion = DistortionModel::kEquidistant;
    c->distortion_coeffs = {-0.01, 0.005, -0.002, 0.0005};
  }
  r.right.cx = 316.0;
  r.right.T_bc = Pose(Eigen::Quaterniond(Eigen::AngleAxisd(-2.0 * M_PI / 180.0, Eigen::Vector3d::UnitY())),
                      Eigen::Vector3d(0.12, 0.0, 0.0));
  return r;
}

struct Outcome {
  std::vector<double> err_px;
  StereoMatchStats stats;
  int features = 0;
};

/// Matches the left image's corners into the rendered right image; errors against the right
/// camera's projection of the plane point on each left ray. render_T_lr: the pose the right image
/// is rendered with (the matcher is given rig's); consistent: it is the rig's, so the matches'
/// stereo depths are checked too.
Outcome matchOnPlane(const Rig& rig, const Pose& render_T_lr, bool consistent,
                     const StereoMatcherOptions& opts = {}) {
  Outcome o;
  const cv::Mat base =
      test::loadEurocStaticCam0().empty() ? cv::Mat() : test::loadEurocStaticCam0().front().image;
  EXPECT_FALSE(base.empty()) << "needs " << test::kEurocStaticCam0;
  if (base.empty()) return o;
  const auto left = Camera::create(rig.left);
  const auto right = Camera::create(rig.right);
  EXPECT_TRUE(left.ok() && right.ok());
  // The texture: the EuRoC frame resized to the left camera.
  cv::Mat left_img;
  cv::resize(base, left_img, cv::Size(rig.left.width, rig.left.height));
  const Plane plane;
  const cv::Mat right_img = renderRight(left_img, *left, *right, render_T_lr, plane);
  const FeatureFrame lf = leftFeatures(left_img, *left);
  o.features = static_cast<int>(lf.features.size());
  auto matcher = StereoMatcher::create(opts, rig.left, rig.right);
  EXPECT_TRUE(matcher.ok()) << matcher.status().message();
  if (!matcher.ok()) return o;
  auto m = matcher->match(lf, left_img, right_img, 1);
  EXPECT_TRUE(m.ok()) << m.status().message();
  if (!m.ok()) return o;
  o.stats = matcher->lastStats();
  EXPECT_EQ(m->cam_id, 1);
  EXPECT_EQ(m->landmark_cam, 0);
  EXPECT_EQ(m->t_ns, lf.t_ns);
  const Pose T_rl = render_T_lr.inverse();
  for (const FeatureObservation& r : m->features) {
    const FeatureObservation& l = lf.features[static_cast<size_t>(r.id)];  // ids are indices here
    const auto p_l = plane.hit(Eigen::Vector3d::Zero(), Eigen::Vector3d(l.xn.x(), l.xn.y(), 1.0));
    if (!p_l) continue;
    const auto truth = right->project(T_rl * *p_l);
    if (!truth) continue;
    o.err_px.push_back((r.px - *truth).norm());
    const auto xn = right->pixelToNormalized(r.px);
    EXPECT_TRUE(xn && (*xn - r.xn).norm() < 1e-9);
    // The stereo depth of the match: the plane's along the left ray (a few % at 0.2 px).
    if (consistent) {
      EXPECT_NEAR(r.depth_m, p_l->z(), 0.05 * p_l->z());
    }
  }
  std::printf(
      "[stereo] %d features, %d candidates, matched %d (lost %d, fb %d, epipolar %d, depth %d), "
      "error median %.3f px, 95%% %.3f px, max %.3f px, %.2f ms\n",
      o.features, o.stats.candidates, o.stats.matched, o.stats.lost_klt, o.stats.rejected_fb,
      o.stats.rejected_epipolar, o.stats.rejected_depth, percentile(o.err_px, 0.5),
      percentile(o.err_px, 0.95), percentile(o.err_px, 1.0), o.stats.ms);
  return o;
}

TEST(StereoMatcher, RecoversTheRightProjectionOfKnownPoints) {
  for (const bool fisheye : {false, true}) {
    SCOPED_TRACE(fisheye ? "equidistant pair" : "EuRoC cam0/cam1 (radial-tangential)");
    const Rig rig = fisheye ? fisheyeRig() : eurocRig();
    const Outcome o = matchOnPlane(rig, rig.left.T_bc.inverse() * rig.right.T_bc, true);
    ASSERT_GE(o.features, 100);
    // Most corners land in the right view (the plane fills both); lost ones are near the edges.
    EXPECT_GE(o.stats.matched, 0.75 * o.features);
    ASSERT_EQ(o.err_px.size(), static_cast<size_t>(o.stats.matched));
    EXPECT_LT(percentile(o.err_px, 0.5), 0.1) << "median [px]";
    EXPECT_LT(percentile(o.err_px, 0.95), 0.3) << "95th percentile [px]";
  }
}

TEST(StereoMatcher, EpipolarCheckRejectsMatchesOfAMiscalibratedPair) {
  // The right image rendered 1 deg pitched against the calibration (a ~8 px vertical shift): LK
  // still finds the points, but off the calibrated epipolar lines, so nearly all are rejected.
  const Rig rig = eurocRig();
  const Pose T_lr = rig.left.T_bc.inverse() * rig.right.T_bc;
  const Pose pitched(T_lr.q * expQuat(Eigen::Vector3d(1.0 * M_PI / 180.0, 0, 0)), T_lr.p);
  const Outcome o = matchOnPlane(rig, pitched, false);
  ASSERT_GE(o.stats.candidates, 100);
  EXPECT_GE(o.stats.rejected_epipolar, 0.8 * o.stats.candidates);
  EXPECT_LE(o.stats.matched, 0.05 * o.stats.candidates);
  // With the threshold opened to 20 px the same matches pass (so it was the epipolar check).
  StereoMatcherOptions loose;
  loose.epipolar_threshold_px = 20.0;
  const Outcome l = matchOnPlane(rig, pitched, false, loose);
  EXPECT_GE(l.stats.matched, 0.7 * l.stats.candidates);
}

TEST(StereoMatcher, EpipolarDistanceAndRayDepths) {
  const Rig rig = eurocRig();
  auto matcher = StereoMatcher::create({}, rig.left, rig.right);
  ASSERT_TRUE(matcher.ok()) << matcher.status().message();
  const auto right = Camera::create(rig.right);
  ASSERT_TRUE(right.ok());
  const Pose T_rl = matcher->T_rl();
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d p_l(0.4 * std::sin(i), 0.3 * std::cos(1.3 * i), 1.0 + 0.15 * i);
    const Eigen::Vector3d p_r = T_rl * p_l;
    const Eigen::Vector2d xn_l = p_l.head<2>() / p_l.z(), xn_r = p_r.head<2>() / p_r.z();
    EXPECT_LT(matcher->epipolarErrorPx(xn_l, xn_r), 1e-9);
    const Eigen::Vector2d d = matcher->rayDepths(xn_l, xn_r);
    EXPECT_NEAR(d.x(), p_l.z(), 1e-9 * p_l.z());
    EXPECT_NEAR(d.y(), p_r.z(), 1e-9 * p_r.z());
    // Along the epipolar line (another depth of the same left ray) the distance stays zero; across
    // it, it grows with the offset: 3 px vertical ≈ 3 px (the EuRoC pair is nearly rectified).
    const Eigen::Vector3d q_r = T_rl * (p_l * 1.7);
    EXPECT_LT(matcher->epipolarErrorPx(xn_l, q_r.head<2>() / q_r.z()), 1e-9);
    const double e = matcher->epipolarErrorPx(xn_l, xn_r + Eigen::Vector2d(0, 3.0 / rig.right.fy));
    EXPECT_NEAR(e, 3.0, 0.1);
  }
  // A camera on top of the other has no baseline: refused. An even window too.
  CameraCalibration same = rig.right;
  same.T_bc = rig.left.T_bc;
  EXPECT_FALSE(StereoMatcher::create({}, rig.left, same).ok());
  StereoMatcherOptions even;
  even.window_px = 20;
  EXPECT_FALSE(StereoMatcher::create(even, rig.left, rig.right).ok());
  StereoMatcherOptions bad;
  bad.epipolar_threshold_px = 0.0;
  EXPECT_FALSE(StereoMatcher::create(bad, rig.left, rig.right).ok());
}

}  // namespace
}  // namespace msvio
