#include "msvio/sensors/rig.h"

#include <cmath>

namespace msvio {
namespace {

bool finitePose(const Pose& T) { return T.p.allFinite() && T.q.coeffs().allFinite() && std::abs(T.q.norm() - 1.0) < 1e-6; }

Status checkCamera(const CameraCalibration& c, size_t k) {
  const std::string who = "rig: camera " + std::to_string(k) + " '" + c.name + "'";
  if (c.width < 1 || c.height < 1) return Status::Errorf("{}: image size {}x{} must be positive", who, c.width, c.height);
  if (!(c.fx > 0 && c.fy > 0 && std::isfinite(c.fx) && std::isfinite(c.fy))) {
    return Status::Errorf("{}: focal lengths fx {}, fy {} must be positive", who, c.fx, c.fy);
  }
  if (!std::isfinite(c.cx) || !std::isfinite(c.cy)) return Status::Errorf("{}: principal point is not finite", who);
  if (c.distortion != DistortionModel::kNone && c.distortion_coeffs.size() != 4) {
    return Status::Errorf("{}: distortion model needs 4 coefficients, got {}", who, c.distortion_coeffs.size());
  }
  if (!(c.rate_hz > 0)) return Status::Errorf("{}: rate_hz {} must be positive", who, c.rate_hz);
  if (!finitePose(c.T_bc)) return Status::Errorf("{}: T_bc is not a finite rigid transform", who);
  if (std::llabs(c.time_offset_ns) >= kNsPerSec) {
    return Status::Errorf("{}: time offset {} ns is a second or more (t_imu = t_cam + offset): check its unit", who,
                          c.time_offset_ns);
  }
  return Status::Ok();
}

}  // namespace

Rig Rig::fromCameras(std::vector<CameraCalibration> cameras) {
  Rig r;
  r.cameras = std::move(cameras);
  return r;
}

bool Rig::imuIsBody() const {
  return imu.T_bi.p.isZero(0.0) && imu.T_bi.q.coeffs() == Eigen::Quaterniond::Identity().coeffs();
}

Status Rig::validate() const {
  if (cameras.empty()) return Status::Error("rig: no camera");
  for (size_t k = 0; k < cameras.size(); ++k) {
    if (Status s = checkCamera(cameras[k], k); !s.ok()) return s;
  }
  const double noise[] = {imu.gyro_noise_density, imu.gyro_random_walk, imu.acc_noise_density, imu.acc_random_walk};
  for (double x : noise) {
    if (!(x > 0) || !std::isfinite(x)) {
      return Status::Errorf("rig: IMU '{}'{}: noise densities and random walks must be positive and finite", imu.name,
                            imu_source.empty() ? "" : " (" + imu_source + ")");
    }
  }
  if (!finitePose(imu.T_bi)) return Status::Errorf("rig: IMU '{}': T_bi is not a finite rigid transform", imu.name);
  for (const DepthCalibration& d : depth) {
    if (d.camera_index < 0 || d.camera_index >= static_cast<int>(cameras.size())) {
      return Status::Errorf("rig: depth camera '{}' is registered to camera {}, but the rig has {} cameras", d.name,
                            d.camera_index, cameras.size());
    }
  }
  return Status::Ok();
}

}  // namespace msvio
