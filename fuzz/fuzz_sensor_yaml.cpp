// libFuzzer target: EuRoC/ASL sensor.yaml (camera, IMU, depth, rangefinder readers). A file
// either fails with a Status or yields a calibration whose numbers are finite and, for a
// camera, that writes and reads back to the same values.
#include <cmath>
#include <cstdint>
#include <string>

#include "fuzz_util.h"
#include "msvio/io/sensor_yaml.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = msvio::fuzz::scratch() / "sensor.yaml";
  msvio::fuzz::writeBytes(path, data, size);
  auto cam = msvio::readCameraSensorYaml(path.string(), "cam0");
  if (cam.ok()) {
    MSVIO_FUZZ_CHECK(cam->width > 0 && cam->height > 0);
    MSVIO_FUZZ_CHECK(std::isfinite(cam->fx) && std::isfinite(cam->fy) && std::isfinite(cam->cx) &&
                     std::isfinite(cam->cy));
    MSVIO_FUZZ_CHECK(cam->T_bc.p.allFinite() && cam->T_bc.q.coeffs().allFinite());
    // Round trip: what the writer produces, the reader must accept with the same intrinsics.
    const auto back_path = msvio::fuzz::scratch() / "sensor_back.yaml";
    MSVIO_FUZZ_CHECK(msvio::writeCameraSensorYaml(back_path.string(), *cam).ok());
    auto back = msvio::readCameraSensorYaml(back_path.string(), "cam0");
    MSVIO_FUZZ_CHECK(back.ok());
    MSVIO_FUZZ_CHECK(back->width == cam->width && back->height == cam->height && back->fx == cam->fx &&
                     back->cy == cam->cy && back->distortion_coeffs == cam->distortion_coeffs);
  }
  auto imu = msvio::readImuSensorYaml(path.string(), "imu0");
  if (imu.ok()) {
    MSVIO_FUZZ_CHECK(std::isfinite(imu->gyro_noise_density) && std::isfinite(imu->acc_random_walk));
  }
  (void)msvio::readDepthSensorYaml(path.string(), msvio::DepthCalibration{});
  (void)msvio::readRangeSensorYaml(path.string(), msvio::RangeCalibration{});
  return 0;
}
