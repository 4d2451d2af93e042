#include <random>

#include <gtest/gtest.h>

#include "msvio/sensors/camera.h"

namespace msvio {
namespace {

CameraCalibration eurocCam0(DistortionModel model) {
  CameraCalibration c;
  c.distortion = model;
  if (model == DistortionModel::kRadialTangential) {
    c.distortion_coeffs = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};  // EuRoC cam0
  } else if (model == DistortionModel::kEquidistant) {
    c.distortion_coeffs = {-0.0113, 0.0458, -0.0412, 0.0130};  // a typical fisheye-ish lens
  }
  return c;
}

class CameraModels : public ::testing::TestWithParam<DistortionModel> {};

TEST_P(CameraModels, JacobianMatchesNumeric) {
  const auto cam = Camera::create(eurocCam0(GetParam()));
  ASSERT_TRUE(cam.ok()) << cam.status().message();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  for (int i = 0; i < 60; ++i) {
    const Eigen::Vector2d xn(u(rng), 0.8 * u(rng));
    Eigen::Matrix2d J;
    cam->normalizedToPixel(xn, &J);
    Eigen::Matrix2d Jn;
    const double h = 1e-6;
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector2d d = h * Eigen::Vector2d::Unit(k);
      Jn.col(k) = (cam->normalizedToPixel(xn + d) - cam->normalizedToPixel(xn - d)) / (2 * h);
    }
    EXPECT_LT((J - Jn).norm(), 1e-5 * (1.0 + J.norm())) << "xn=" << xn.transpose();
  }
}

TEST_P(CameraModels, UnprojectInvertsProject) {
  const auto cam = Camera::create(eurocCam0(GetParam()));
  ASSERT_TRUE(cam.ok());
  for (int v = 0; v < cam->height(); v += 37) {
    for (int u = 0; u < cam->width(); u += 41) {
      const Eigen::Vector2d uv(u, v);
      const auto b = cam->unprojectBearing(uv);
      ASSERT_TRUE(b.has_value()) << uv.transpose();
      const auto back = cam->project(3.0 * *b);
      ASSERT_TRUE(back.has_value());
      EXPECT_LT((*back - uv).norm(), 1e-6) << uv.transpose();
    }
  }
}

INSTANTIATE_TEST_SUITE_P(All, CameraModels,
                         ::testing::Values(DistortionModel::kNone, DistortionModel::kRadialTangential,
                                           DistortionModel::kEquidistant));

TEST(Camera, RejectsBadCalibration) {
  CameraCalibration c = eurocCam0(DistortionModel::kRadialTangential);
  c.distortion_coeffs.pop_back();
  auto cam = Camera::create(c);
  ASSERT_FALSE(cam.ok());
  EXPECT_NE(cam.status().message().find("4 coefficients"), std::string::npos);
  c = eurocCam0(DistortionModel::kNone);
  c.fx = -1;
  EXPECT_FALSE(Camera::create(c).ok());
}

TEST(Camera, BehindCameraNotProjected) {
  const auto cam = Camera::create(eurocCam0(DistortionModel::kNone));
  ASSERT_TRUE(cam.ok());
  EXPECT_FALSE(cam->project(Eigen::Vector3d(0, 0, -1)).has_value());
  const auto uv = cam->project(Eigen::Vector3d(0, 0, 2));
  ASSERT_TRUE(uv.has_value());
  EXPECT_NEAR(uv->x(), 367.215, 1e-12);
}

}  // namespace
}  // namespace msvio
