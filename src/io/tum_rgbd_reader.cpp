#include "msvio/io/tum_rgbd_reader.h"

#include <fmt/format.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "csv_util.h"
#include "dataset_impl.h"
#include "msvio/core/logging.h"
#include "msvio/io/euroc_reader.h"

namespace msvio {

namespace fs = std::filesystem;
using io_detail::ImageIndex;
using io_detail::TimeFormat;

namespace {

bool isFile(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

/// ETH3D SLAM datasets use the TUM RGB-D layout plus calibration.txt with "fx fy cx cy".
Status readCalibrationTxt(const std::string& path, CameraCalibration& cam) {
  io_detail::LineReader reader(path);
  if (!reader.isOpen()) return Status::Errorf("{}: cannot open file", path);
  std::string_view line;
  while (reader.next(line)) {
    if (io_detail::isCommentOrBlank(line)) continue;
    std::string_view f[5];
    const size_t n = io_detail::splitFields(line, ' ', f, 5);
    double v[4];
    bool ok = n == 4;
    for (size_t i = 0; i < 4 && ok; ++i)
      ok = io_detail::parseDouble(f[i], v[i]) == io_detail::NumberParse::kOk;
    if (!ok || !(v[0] > 0 && v[1] > 0)) {
      return Status::Errorf("{}:{}: expected 'fx fy cx cy' with positive focal lengths", path,
                            reader.lineNumber());
    }
    cam.fx = v[0];
    cam.fy = v[1];
    cam.cx = v[2];
    cam.cy = v[3];
    return Status::Ok();
  }
  return Status::Errorf("{}: no 'fx fy cx cy' line", path);
}

}  // namespace

bool isTumRgbdFolder(const std::string& path) { return isFile(fs::path(path) / "rgb.txt"); }

Result<DatasetReader> openTumRgbd(const std::string& path, const DatasetOptions& options,
                                  const std::string& logger_name) {
  if (Status s = validateOptions(options); !s.ok()) return s.withContext("dataset options");
  const fs::path root(path);
  std::error_code ec;
  if (!fs::is_directory(root, ec)) return Status::Errorf("{}: no such folder", path);
  if (!isFile(root / "rgb.txt"))
    return Status::Errorf("{}: missing TUM RGB-D image list", (root / "rgb.txt").string());

  auto d = std::make_unique<DatasetReader::Impl>();
  d->format = "tum-rgbd";
  d->root = root.string();
  d->options = options;
  d->logger = getLogger(logger_name);

  CameraCalibration cam;
  cam.name = "rgb";
  cam.width = 640;
  cam.height = 480;
  cam.fx = options.tum_intrinsics[0];
  cam.fy = options.tum_intrinsics[1];
  cam.cx = options.tum_intrinsics[2];
  cam.cy = options.tum_intrinsics[3];
  cam.distortion = DistortionModel::kNone;
  cam.rate_hz = 30.0;
  if (isFile(root / "calibration.txt")) {
    if (Status s = readCalibrationTxt((root / "calibration.txt").string(), cam); !s.ok()) return s;
  }

  ImageIndex rgb;
  rgb.name = "rgb";
  rgb.csv_path = (root / "rgb.txt").string();
  rgb.dir = root.string() + "/";
  if (Status s = d->readImageIndex(rgb, ' ', TimeFormat::kSeconds); !s.ok()) return s;
  // The image size is not in any TUM file: take it from the first readable image's header.
  for (size_t i = 0; i < rgb.t_ns.size() && i < 10; ++i) {
    const cv::Mat first = cv::imread(rgb.path(i), cv::IMREAD_GRAYSCALE);
    if (!first.empty()) {
      cam.width = first.cols;
      cam.height = first.rows;
      break;
    }
  }
  rgb.expect_width = cam.width;
  rgb.expect_height = cam.height;
  d->cameras.push_back(cam);
  d->cam_streams.push_back(std::move(rgb));

  if (options.use_depth && isFile(root / "depth.txt")) {
    ImageIndex depth;
    depth.name = "depth";
    depth.csv_path = (root / "depth.txt").string();
    depth.dir = root.string() + "/";
    depth.depth_scale = options.tum_depth_scale;
    depth.expect_width = cam.width;
    depth.expect_height = cam.height;
    if (Status s = d->readImageIndex(depth, ' ', TimeFormat::kSeconds); !s.ok()) return s;
    DepthCalibration dc;
    dc.name = "depth";
    dc.camera_index = 0;
    dc.scale_m = options.tum_depth_scale;
    d->depth_cams.push_back(dc);
    d->depth_streams.push_back(std::move(depth));
  }
  if (isFile(root / "accelerometer.txt")) {
    size_t rows = 0;
    auto& acc = d->accel_samples;
    Status s = d->readNumericTable((root / "accelerometer.txt").string(), ' ', TimeFormat::kSeconds, 3, rows,
                                   [&acc](Timestamp t, const double* v, int) {
                                     acc.emplace_back(t, Eigen::Vector3d(v[0], v[1], v[2]));
                                   });
    if (!s.ok()) return s;
  }
  if (isFile(root / "groundtruth.txt")) {
    d->ground_truth.push_back(
        GroundTruthSource{"groundtruth.txt", (root / "groundtruth.txt").string(), "tum"});
  }
  return DatasetReader(std::move(d));
}

Result<DatasetReader> openDataset(const std::string& path, const DatasetOptions& options,
                                  const std::string& logger_name) {
  if (isTumRgbdFolder(path)) return openTumRgbd(path, options, logger_name);
  if (isEurocFolder(path)) return openEuroc(path, options, logger_name);
  std::error_code ec;
  if (!fs::is_directory(path, ec)) return Status::Errorf("{}: no such folder", path);
  return Status::Errorf(
      "{}: neither an EuRoC/ASL folder (mav0/, camN/, imu0/) nor a TUM RGB-D folder (rgb.txt)", path);
}

}  // namespace msvio
