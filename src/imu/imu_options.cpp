// ImuOptions: the IMU noise precedence (rig calibration, then configuration overrides).
#include <fmt/format.h>

#include "msvio/imu/imu_options.h"

namespace msvio {

void ImuOptions::keysLoaded(const std::vector<std::string>& keys) {
  for (const std::string& k : keys) {
    if (k == "acc_noise_density") noise_overrides.acc_noise_density = true;
    if (k == "gyro_noise_density") noise_overrides.gyro_noise_density = true;
    if (k == "acc_random_walk") noise_overrides.acc_random_walk = true;
    if (k == "gyro_random_walk") noise_overrides.gyro_random_walk = true;
  }
}

Status ImuOptions::overrideNoise(const std::string& key, double value) {
  if (key == "acc_noise_density") {
    acc_noise_density = value;
  } else if (key == "gyro_noise_density") {
    gyro_noise_density = value;
  } else if (key == "acc_random_walk") {
    acc_random_walk = value;
  } else if (key == "gyro_random_walk") {
    gyro_random_walk = value;
  } else {
    return Status::Errorf("ImuOptions::overrideNoise: '{}' is not one of acc_noise_density, gyro_noise_density, "
                          "acc_random_walk, gyro_random_walk", key);
  }
  keysLoaded({key});
  return Status::Ok();
}

ImuOptions ImuOptions::withNoiseFrom(const ImuCalibration& calib) const {
  ImuOptions out = *this;
  if (!noise_overrides.acc_noise_density) out.acc_noise_density = calib.acc_noise_density;
  if (!noise_overrides.gyro_noise_density) out.gyro_noise_density = calib.gyro_noise_density;
  if (!noise_overrides.acc_random_walk) out.acc_random_walk = calib.acc_random_walk;
  if (!noise_overrides.gyro_random_walk) out.gyro_random_walk = calib.gyro_random_walk;
  return out;
}

std::string ImuOptions::describeNoise(const std::string& calib_source) const {
  const std::string rig = calib_source.empty() ? "default" : calib_source;
  auto one = [&rig](const char* name, double value, bool overridden) {
    return fmt::format("{} {} ({})", name, value, overridden ? "config" : rig);
  };
  return fmt::format("{}, {}, {}, {}", one("acc_noise_density", acc_noise_density, noise_overrides.acc_noise_density),
                     one("gyro_noise_density", gyro_noise_density, noise_overrides.gyro_noise_density),
                     one("acc_random_walk", acc_random_walk, noise_overrides.acc_random_walk),
                     one("gyro_random_walk", gyro_random_walk, noise_overrides.gyro_random_walk));
}

}  // namespace msvio
