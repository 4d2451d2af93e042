#pragma once
/// @file Camera models: pinhole with radial-tangential or equidistant distortion.
/// A camera maps a point on the normalized image plane (x/z, y/z) to pixels and back.
/// Templated on the scalar where used inside Ceres; analytic Jacobians are tested against
/// numeric differentiation (tests/sensors).

#include <optional>

#include <Eigen/Core>

#include "msvio/core/status.h"
#include "msvio/sensors/calibration.h"

namespace msvio {

class Camera {
 public:
  /// Fails with a message if the calibration is inconsistent (coefficient count, sizes).
  static Result<Camera> create(const CameraCalibration& calib);

  const CameraCalibration& calibration() const { return calib_; }
  int width() const { return calib_.width; }
  int height() const { return calib_.height; }

  /// Normalized-plane point (undistorted) → distorted pixel. J (optional) = d pixel / d normalized.
  Eigen::Vector2d normalizedToPixel(const Eigen::Vector2d& xn, Eigen::Matrix2d* J = nullptr) const;

  /// Pixel → undistorted normalized-plane point (iterative inverse of the distortion).
  /// Returns std::nullopt if the inversion does not converge (far outside the lens's valid area).
  std::optional<Eigen::Vector2d> pixelToNormalized(const Eigen::Vector2d& uv) const;

  /// Camera-frame 3D point → pixel; nullopt if behind the camera (z <= 1e-6).
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& p_c) const;

  /// Pixel → unit bearing vector in the camera frame.
  std::optional<Eigen::Vector3d> unprojectBearing(const Eigen::Vector2d& uv) const;

  bool inImage(const Eigen::Vector2d& uv, double border = 0.0) const {
    return uv.x() >= border && uv.y() >= border && uv.x() <= calib_.width - 1 - border &&
           uv.y() <= calib_.height - 1 - border;
  }

 private:
  explicit Camera(const CameraCalibration& c) : calib_(c) {}
  /// Distortion on the normalized plane: xn → xd, with Jacobian d xd / d xn.
  Eigen::Vector2d distort(const Eigen::Vector2d& xn, Eigen::Matrix2d* J) const;
  CameraCalibration calib_;
};

}  // namespace msvio
