#pragma once
// Shared helpers of the front-end tests: the static EuRoC V1_01 excerpt and its cam0 model.

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "msvio/core/time.h"
#include "msvio/sensors/camera.h"

namespace msvio::test {

inline const std::string kEurocStaticCam0 = "../shared/data/euroc_v101_static/mav0/cam0/data";

/// EuRoC cam0 calibration, copied from
/// ../shared/data/euroc_v101_static/mav0/cam0/sensor.yaml (intrinsics and radial-tangential
/// distortion; the io/ reader is not used here so that the front-end tests stand alone).
inline CameraCalibration eurocCam0Calibration() {
  CameraCalibration c;
  c.width = 752;
  c.height = 480;
  c.fx = 458.654;
  c.fy = 457.296;
  c.cx = 367.215;
  c.cy = 248.375;
  c.distortion = DistortionModel::kRadialTangential;
  c.distortion_coeffs = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  c.rate_hz = 20.0;
  return c;
}

struct StampedImage {
  Timestamp t_ns = 0;
  cv::Mat image;
};

/// All cam0 images sorted by name (= by time stamp, the file names are ns stamps).
inline std::vector<StampedImage> loadEurocStaticCam0() {
  std::vector<std::string> files;
  if (!std::filesystem::is_directory(kEurocStaticCam0)) return {};
  for (const auto& e : std::filesystem::directory_iterator(kEurocStaticCam0)) {
    if (e.path().extension() == ".png") files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  std::vector<StampedImage> out;
  for (const auto& f : files) {
    StampedImage s;
    s.t_ns = std::stoll(std::filesystem::path(f).stem().string());
    s.image = cv::imread(f, cv::IMREAD_GRAYSCALE);
    if (s.image.empty()) return {};
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace msvio::test
