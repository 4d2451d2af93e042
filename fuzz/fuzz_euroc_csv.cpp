// libFuzzer target: EuRoC/ASL imu0/data.csv and cam0/data.csv (byte 0 picks which file gets
// the input; the other is a valid fixed file), read through openEuroc and the merged stream with
// every image loaded. Invariants: no crash, a non-decreasing merged stream, finite IMU values.
#include <cmath>
#include <cstdint>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <variant>

#include "fuzz_util.h"
#include "msvio/io/euroc_reader.h"
#include "msvio/io/sensor_yaml.h"

namespace {

namespace fs = std::filesystem;
using msvio::fuzz::scratch;

const std::string kImuCsv = "#timestamp,wx,wy,wz,ax,ay,az\n1000,0,0,0,0,0,9.8\n6000,0,0,0,0,0,9.8\n";
const std::string kCamCsv = "#timestamp,filename\n1000,a.png\n3000,b.png\n";

const fs::path& root() {
  static const fs::path r = [] {
    const fs::path mav0 = scratch() / "mav0";
    fs::create_directories(mav0 / "cam0" / "data");
    fs::create_directories(mav0 / "imu0");
    msvio::CameraCalibration cam;
    cam.width = 16;
    cam.height = 12;
    if (!msvio::writeCameraSensorYaml((mav0 / "cam0" / "sensor.yaml").string(), cam).ok()) std::abort();
    if (!msvio::writeImuSensorYaml((mav0 / "imu0" / "sensor.yaml").string(), msvio::ImuCalibration{}).ok()) {
      std::abort();
    }
    cv::imwrite((mav0 / "cam0" / "data" / "a.png").string(), cv::Mat(12, 16, CV_8UC1, cv::Scalar(9)));
    cv::imwrite((mav0 / "cam0" / "data" / "b.png").string(), cv::Mat(12, 16, CV_8UC3, cv::Scalar(1, 2, 3)));
    cv::imwrite((mav0 / "cam0" / "data" / "c.png").string(), cv::Mat(11, 16, CV_8UC1, cv::Scalar(9)));
    return mav0;
  }();
  return r;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const fs::path& mav0 = root();
  const bool fuzz_imu = (data[0] & 1) != 0;
  const bool check_files = (data[0] & 2) == 0;
  msvio::fuzz::writeBytes(mav0 / (fuzz_imu ? "imu0" : "cam0") / "data.csv", data + 1, size - 1);
  msvio::fuzz::writeText(mav0 / (fuzz_imu ? "cam0" : "imu0") / "data.csv", fuzz_imu ? kCamCsv : kImuCsv);
  msvio::DatasetOptions opts;
  opts.max_logged_warnings = 0;
  opts.check_image_files = check_files;
  auto reader = msvio::openEuroc(mav0.string(), opts);
  if (!reader.ok()) return 0;
  for (const auto& s : reader->imuSamples()) {
    MSVIO_FUZZ_CHECK(s.gyro.allFinite() && s.acc.allFinite());
  }
  msvio::LoadedMeasurement m;
  msvio::Timestamp last = std::numeric_limits<msvio::Timestamp>::min();
  size_t n = 0;
  while (reader->nextLoaded(m)) {
    const msvio::Timestamp t = std::visit([](const auto& x) { return x.t_ns; }, m);
    MSVIO_FUZZ_CHECK(t >= last);
    last = t;
    if (const auto* img = std::get_if<msvio::ImageFrame>(&m)) {
      MSVIO_FUZZ_CHECK(img->image.cols == 16 && img->image.rows == 12);
    }
    ++n;
  }
  MSVIO_FUZZ_CHECK(n <= reader->size());
  return 0;
}
