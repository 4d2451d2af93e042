#include "msvio/sensors/camera.h"

#include <cmath>

namespace msvio {

Result<Camera> Camera::create(const CameraCalibration& c) {
  if (c.width <= 0 || c.height <= 0) {
    return Status::Errorf("camera '{}': resolution {}x{} must be positive", c.name, c.width, c.height);
  }
  if (!(c.fx > 0 && c.fy > 0) || !std::isfinite(c.cx) || !std::isfinite(c.cy)) {
    return Status::Errorf("camera '{}': focal lengths must be positive and the principal point finite", c.name);
  }
  const size_t n = c.distortion_coeffs.size();
  switch (c.distortion) {
    case DistortionModel::kNone:
      if (n != 0) return Status::Errorf("camera '{}': pinhole model takes no distortion coefficients, got {}", c.name, n);
      break;
    case DistortionModel::kRadialTangential:
      if (n != 4) return Status::Errorf("camera '{}': radial-tangential needs 4 coefficients (k1 k2 p1 p2), got {}", c.name, n);
      break;
    case DistortionModel::kEquidistant:
      if (n != 4) return Status::Errorf("camera '{}': equidistant needs 4 coefficients (k1 k2 k3 k4), got {}", c.name, n);
      break;
  }
  for (double d : c.distortion_coeffs) {
    if (!std::isfinite(d)) return Status::Errorf("camera '{}': distortion coefficient is not finite", c.name);
  }
  return Camera(c);
}

Eigen::Vector2d Camera::distort(const Eigen::Vector2d& xn, Eigen::Matrix2d* J) const {
  const double x = xn.x(), y = xn.y();
  const auto& k = calib_.distortion_coeffs;
  switch (calib_.distortion) {
    case DistortionModel::kNone:
      if (J) J->setIdentity();
      return xn;
    case DistortionModel::kRadialTangential: {
      // xd = x (1 + k1 r² + k2 r⁴) + 2 p1 x y + p2 (r² + 2x²), yd likewise (OpenCV / EuRoC).
      const double k1 = k[0], k2 = k[1], p1 = k[2], p2 = k[3];
      const double r2 = x * x + y * y;
      const double radial = 1.0 + k1 * r2 + k2 * r2 * r2;
      const Eigen::Vector2d xd(x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
                               y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y);
      if (J) {
        const double dradial_dr2 = k1 + 2 * k2 * r2;
        (*J)(0, 0) = radial + 2 * x * x * dradial_dr2 + 2 * p1 * y + 6 * p2 * x;
        (*J)(0, 1) = 2 * x * y * dradial_dr2 + 2 * p1 * x + 2 * p2 * y;
        (*J)(1, 0) = 2 * x * y * dradial_dr2 + 2 * p1 * x + 2 * p2 * y;
        (*J)(1, 1) = radial + 2 * y * y * dradial_dr2 + 6 * p1 * y + 2 * p2 * x;
      }
      return xd;
    }
    case DistortionModel::kEquidistant: {
      // θ_d = θ (1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸), xd = (θ_d / r) xn, θ = atan(r).
      const double r2 = x * x + y * y;
      const double r = std::sqrt(r2);
      if (r < 1e-9) {
        if (J) J->setIdentity();
        return xn;
      }
      const double th = std::atan(r);
      const double th2 = th * th;
      const double poly = 1 + th2 * (k[0] + th2 * (k[1] + th2 * (k[2] + th2 * k[3])));
      const double thd = th * poly;
      const double s = thd / r;
      if (J) {
        // d θ_d / d θ, d θ / d r = 1 / (1 + r²); d s / d r = (θ_d' r - θ_d) / r².
        const double dthd_dth = 1 + th2 * (3 * k[0] + th2 * (5 * k[1] + th2 * (7 * k[2] + th2 * 9 * k[3])));
        const double dthd_dr = dthd_dth / (1.0 + r2);
        const double ds_dr = (dthd_dr * r - thd) / r2;
        const Eigen::Vector2d dr_dxn = xn / r;
        *J = s * Eigen::Matrix2d::Identity() + xn * (ds_dr * dr_dxn.transpose());
      }
      return s * xn;
    }
  }
  if (J) J->setIdentity();
  return xn;
}

Eigen::Vector2d Camera::normalizedToPixel(const Eigen::Vector2d& xn, Eigen::Matrix2d* J) const {
  Eigen::Matrix2d Jd;
  const Eigen::Vector2d xd = distort(xn, J ? &Jd : nullptr);
  if (J) {
    *J = Jd;
    J->row(0) *= calib_.fx;
    J->row(1) *= calib_.fy;
  }
  return Eigen::Vector2d(calib_.fx * xd.x() + calib_.cx, calib_.fy * xd.y() + calib_.cy);
}

std::optional<Eigen::Vector2d> Camera::pixelToNormalized(const Eigen::Vector2d& uv) const {
  const Eigen::Vector2d xd((uv.x() - calib_.cx) / calib_.fx, (uv.y() - calib_.cy) / calib_.fy);
  if (calib_.distortion == DistortionModel::kNone) return xd;
  // Gauss-Newton on distort(xn) = xd, starting from xd; converges in a few steps in the
  // lens's valid region.
  Eigen::Vector2d xn = xd;
  for (int it = 0; it < 30; ++it) {
    Eigen::Matrix2d J;
    const Eigen::Vector2d err = distort(xn, &J) - xd;
    if (err.squaredNorm() < 1e-24) return xn;
    const double det = J.determinant();
    if (!(std::abs(det) > 1e-12)) return std::nullopt;
    xn -= J.inverse() * err;
    if (!xn.allFinite()) return std::nullopt;
  }
  Eigen::Matrix2d J;
  if ((distort(xn, &J) - xd).norm() < 1e-9) return xn;
  return std::nullopt;
}

std::optional<Eigen::Vector2d> Camera::project(const Eigen::Vector3d& p_c) const {
  if (!(p_c.z() > 1e-6)) return std::nullopt;
  return normalizedToPixel(p_c.head<2>() / p_c.z());
}

std::optional<Eigen::Vector3d> Camera::unprojectBearing(const Eigen::Vector2d& uv) const {
  const auto xn = pixelToNormalized(uv);
  if (!xn) return std::nullopt;
  return Eigen::Vector3d(xn->x(), xn->y(), 1.0).normalized();
}

}  // namespace msvio
