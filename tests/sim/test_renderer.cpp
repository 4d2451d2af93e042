// Renderer geometry: known 3D points projected with the calibration land on rendered disc
// markers within 0.1 px for pinhole, radial-tangential and equidistant cameras; depth agrees
// with ray casting; texture filtering, exposure schedule, masks and determinism.
#include <cmath>

#include <gtest/gtest.h>

#include "msvio/core/so3.h"
#include "msvio/sim/renderer.h"

namespace msvio::sim {
namespace {

CameraCalibration cam(DistortionModel model) {
  CameraCalibration c;  // EuRoC cam0 intrinsics
  c.distortion = model;
  if (model == DistortionModel::kRadialTangential) {
    c.distortion_coeffs = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  } else if (model == DistortionModel::kEquidistant) {
    c.distortion_coeffs = {-0.0113, 0.0458, -0.0412, 0.0130};
  }
  return c;
}

/// Wall in the plane y = 1.5 m carrying a grid of disc markers; returns the marker centres.
Scene markerWall(std::vector<Eigen::Vector3d>* centres) {
  TextureSpec spec;
  spec.type = "markers";
  spec.texel_m = 0.002;
  spec.size = 2048;
  spec.mean = 0.1;
  spec.marker_radius_m = 0.012;
  Rect wall;
  wall.origin = Eigen::Vector3d(-1.8, 1.5, -1.2);
  wall.e_u = Eigen::Vector3d::UnitX();
  wall.e_v = Eigen::Vector3d::UnitZ();
  wall.size_u = 3.6;
  wall.size_v = 2.4;
  for (int i = 0; i < 9; ++i) {
    for (int j = 0; j < 6; ++j) {
      const double u = 0.3 + 0.375 * i, v = 0.25 + 0.38 * j;
      spec.markers.push_back(u);
      spec.markers.push_back(v);
      centres->push_back(wall.origin + u * wall.e_u + v * wall.e_v);
    }
  }
  Scene s;
  wall.texture = s.addTexture(Texture::create(spec, 1).value());
  s.rects.push_back(wall);
  return s;
}

Pose lookingAtWall() {
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d::UnitX();
  R.col(1) = -Eigen::Vector3d::UnitZ();
  R.col(2) = Eigen::Vector3d::UnitY();
  // A slight oblique view so that the plane is not fronto-parallel.
  R = R * expSO3(Eigen::Vector3d(0.05, -0.12, 0.03));
  return Pose(Eigen::Quaterniond(R), Eigen::Vector3d(0.05, 0.0, 0.02));
}

class RendererModels : public ::testing::TestWithParam<std::tuple<DistortionModel, int>> {};

TEST_P(RendererModels, MarkersLandOnProjectedPoints) {
  const auto [model, ss] = GetParam();
  std::vector<Eigen::Vector3d> centres;
  const Scene scene = markerWall(&centres);
  RenderOptions o;
  o.noise_sigma = 0.0;
  o.black_level = 0.0;
  o.supersample = ss;
  auto r = CameraRenderer::create(cam(model), o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const Pose T_wc = lookingAtWall();
  cv::Mat img, depth;
  r->render(scene, {T_wc}, 1.0, 0, &img, &depth);
  const double bg = 0.1 * o.white_dn;
  int checked = 0;
  double worst = 0.0;
  for (const Eigen::Vector3d& X : centres) {
    const Eigen::Vector3d X_c = T_wc.inverse() * X;
    const auto uv = r->camera().project(X_c);
    if (!uv || !r->camera().inImage(*uv, 12)) continue;
    // Intensity-weighted centroid of the disc above the background in a 25x25 window.
    double sw = 0, su = 0, sv = 0;
    const int cx = static_cast<int>(std::lround(uv->x())), cy = static_cast<int>(std::lround(uv->y()));
    for (int y = cy - 12; y <= cy + 12; ++y) {
      for (int x = cx - 12; x <= cx + 12; ++x) {
        const double w = std::max(0.0, img.at<uint8_t>(y, x) - bg - 1.0);
        sw += w;
        su += w * x;
        sv += w * y;
      }
    }
    ASSERT_GT(sw, 100.0) << "no marker rendered near " << uv->transpose();
    const double err = (Eigen::Vector2d(su / sw, sv / sw) - *uv).norm();
    worst = std::max(worst, err);
    EXPECT_LT(err, 0.1) << "marker at " << uv->transpose();
    // Depth image: z of the point.
    EXPECT_NEAR(depth.at<float>(cy, cx), X_c.z(), 0.01);
    ++checked;
  }
  EXPECT_GE(checked, 20);  // 26 (pinhole) to 40 (distorted, wider) markers in view
  std::printf("model %d ss %d: %d markers, worst centroid error %.4f px\n", static_cast<int>(model), ss,
              checked, worst);
}

INSTANTIATE_TEST_SUITE_P(AllModels, RendererModels,
                         ::testing::Combine(::testing::Values(DistortionModel::kNone,
                                                              DistortionModel::kRadialTangential,
                                                              DistortionModel::kEquidistant),
                                            ::testing::Values(1, 2)));

TEST(Renderer, DepthMatchesRayCastInRoom) {
  SceneSpec spec;
  spec.floor.size = spec.walls.size = spec.ceiling.size = 256;
  spec.clutter_boxes = 5;
  spec.clutter.size = 64;
  auto scene = buildScene(spec, 3);
  ASSERT_TRUE(scene.ok()) << scene.status().message();
  RenderOptions o;
  auto r = CameraRenderer::create(cam(DistortionModel::kRadialTangential), o);
  ASSERT_TRUE(r.ok());
  const Pose T_wc(Eigen::Quaterniond(expSO3(Eigen::Vector3d(1.3, 0.4, 0.2))), Eigen::Vector3d(0.3, -0.5, 1.1));
  cv::Mat img, depth;
  r->render(*scene, {T_wc}, 1.0, 0, &img, &depth);
  double max_err = 0;
  int n = 0;
  for (int y = 3; y < 480; y += 37) {
    for (int x = 5; x < 752; x += 41) {
      const auto b = r->camera().unprojectBearing(Eigen::Vector2d(x, y));
      ASSERT_TRUE(b.has_value());
      const Eigen::Vector3d bn = b->normalized();
      const auto hit = scene->castRay(T_wc.p, T_wc.q * bn);
      ASSERT_TRUE(hit.has_value());  // closed room: every ray hits
      max_err = std::max(max_err, std::abs(depth.at<float>(y, x) - hit->range * bn.z()));
      ++n;
    }
  }
  EXPECT_GT(n, 100);
  EXPECT_LT(max_err, 1e-3);  // float ray cast vs double: sub-millimetre
  // A textured room: the image has contrast everywhere (mean gradient well above noise).
  cv::Scalar mean, sd;
  cv::meanStdDev(img, mean, sd);
  EXPECT_GT(sd[0], 15.0);
  EXPECT_GT(mean[0], 60.0);
  EXPECT_LT(mean[0], 190.0);
}

TEST(Renderer, ExposureScheduleMaskNoiseAndDeterminism) {
  std::vector<Eigen::Vector3d> centres;
  const Scene scene = markerWall(&centres);
  RenderOptions o;
  o.exposure_schedule = {25.0, 0.1};
  o.mask_rects = {0, 400, 751, 479};
  o.noise_sigma = 2.0;
  EXPECT_DOUBLE_EQ(o.gainAt(24.9), 1.0);
  EXPECT_DOUBLE_EQ(o.gainAt(25.0), 0.1);
  auto r = CameraRenderer::create(cam(DistortionModel::kNone), o);
  ASSERT_TRUE(r.ok());
  cv::Mat a, b, c, dark;
  r->render(scene, {lookingAtWall()}, o.gainAt(1.0), 5, &a);
  r->render(scene, {lookingAtWall()}, o.gainAt(1.0), 5, &b);
  r->render(scene, {lookingAtWall()}, o.gainAt(1.0), 6, &c);
  r->render(scene, {lookingAtWall()}, o.gainAt(30.0), 5, &dark);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_L1), 0.0);
  // Different noise seeds: the difference has the noise's std (√2 · σ).
  cv::Mat diff;
  cv::subtract(a, c, diff, cv::noArray(), CV_32F);
  cv::Scalar m, sd;
  cv::meanStdDev(diff(cv::Rect(0, 0, 752, 400)), m, sd);
  EXPECT_NEAR(sd[0], std::sqrt(2.0) * 2.0, 0.3);
  EXPECT_EQ(cv::countNonZero(a(cv::Rect(0, 400, 752, 80))), 0);  // masked
  EXPECT_LT(cv::mean(dark)[0], 0.2 * cv::mean(a)[0] + 3.0);      // lights off
}

TEST(Renderer, MipFilteringSuppressesAliasing) {
  // A fine checkerboard seen from far away must average to mid-grey (no moiré): the standard
  // deviation of the image is small compared with the checker's contrast.
  TextureSpec spec;
  spec.type = "checker";
  spec.texel_m = 0.002;
  spec.size = 512;
  spec.feature_scale_m = 0.008;  // 4-texel squares, far below the pixel footprint at 20 m
  Scene scene;
  Rect wall;
  wall.origin = Eigen::Vector3d(-50, 20, -50);
  wall.e_u = Eigen::Vector3d::UnitX();
  wall.e_v = Eigen::Vector3d::UnitZ();
  wall.size_u = wall.size_v = 100;
  wall.texture = scene.addTexture(Texture::create(spec, 1).value());
  scene.rects.push_back(wall);
  RenderOptions o;
  o.noise_sigma = 0;
  auto r = CameraRenderer::create(cam(DistortionModel::kNone), o);
  ASSERT_TRUE(r.ok());
  Pose T_wc = lookingAtWall();
  cv::Mat img;
  r->render(scene, {T_wc}, 1.0, 0, &img);
  cv::Scalar m, sd;
  cv::meanStdDev(img, m, sd);
  EXPECT_LT(sd[0], 2.0);
  EXPECT_NEAR(m[0], o.black_level + 0.5 * o.white_dn, 3.0);
}

}  // namespace
}  // namespace msvio::sim
