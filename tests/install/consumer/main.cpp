// A downstream program using the installed msvio package.
#include <cstdio>

#include <msvio/core/so3.h>
#include <msvio/sensors/camera.h>

int main() {
  msvio::CameraCalibration calib;
  auto cam = msvio::Camera::create(calib);
  if (!cam.ok()) {
    std::fprintf(stderr, "%s\n", cam.status().message().c_str());
    return 1;
  }
  const auto uv = cam->project(Eigen::Vector3d(0.1, -0.2, 2.0));
  const Eigen::Vector3d phi = msvio::logSO3(msvio::expSO3(Eigen::Vector3d(0.1, 0.2, 0.3)));
  if (!uv || (phi - Eigen::Vector3d(0.1, 0.2, 0.3)).norm() > 1e-9) return 1;
  std::printf("consumer ok: u=%.3f v=%.3f\n", uv->x(), uv->y());
  return 0;
}
