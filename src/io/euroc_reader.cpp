#include "msvio/io/euroc_reader.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>

#include "dataset_impl.h"
#include "msvio/core/logging.h"
#include "msvio/io/sensor_yaml.h"

namespace msvio {

namespace fs = std::filesystem;
using io_detail::ImageIndex;
using io_detail::TimeFormat;

namespace {

/// Number N of a folder named `prefix`N (N all digits), or -1.
int folderNumber(const std::string& name, const std::string& prefix) {
  if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) return -1;
  int n = 0;
  for (size_t i = prefix.size(); i < name.size(); ++i) {
    if (name[i] < '0' || name[i] > '9' || n > 100000) return -1;
    n = n * 10 + (name[i] - '0');
  }
  return n;
}

bool isDir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

bool isFile(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

/// Sub-folders of `dir` (non-throwing; an unreadable folder gives an error).
Result<std::vector<fs::path>> listSubfolders(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  fs::directory_iterator it(dir, ec), end;
  for (; !ec && it != end; it.increment(ec)) {
    std::error_code ec2;
    if (it->is_directory(ec2)) out.push_back(it->path());
  }
  if (ec) return Status::Errorf("{}: cannot list folder: {}", dir.string(), ec.message());
  std::sort(out.begin(), out.end());
  return out;
}

/// Resolves `path` to its mav0 folder.
Result<fs::path> findMav0(const std::string& path) {
  const fs::path p(path);
  if (!isDir(p)) return Status::Errorf("{}: no such folder", path);
  if (isDir(p / "mav0")) return p / "mav0";
  auto subs = listSubfolders(p);
  if (!subs.ok()) return subs.status();
  for (const auto& sub : *subs) {
    const std::string name = sub.filename().string();
    if (folderNumber(name, "cam") >= 0 || name == "imu0") return p;
  }
  return Status::Errorf("{}: not an EuRoC/ASL folder (no mav0/ inside, and no camN/ or imu0/)", path);
}

Status requireFile(const fs::path& p, const char* what) {
  if (isFile(p)) return Status::Ok();
  return Status::Errorf("{}: missing {}", p.string(), what);
}

Status openImu(DatasetReader::Impl& d, const fs::path& dir) {
  const fs::path csv = dir / "data.csv";
  const fs::path yaml = dir / "sensor.yaml";
  if (Status s = requireFile(csv, "IMU data file"); !s.ok()) return s;
  if (Status s = requireFile(yaml, "IMU calibration (sensor.yaml)"); !s.ok()) return s;
  auto calib = readImuSensorYaml(yaml.string(), dir.filename().string());
  if (!calib.ok()) return calib.status();
  d.imu = *calib;
  d.imu_csv = csv.string();
  auto& samples = d.imu_samples;
  std::error_code ec;
  const uintmax_t bytes = fs::file_size(csv, ec);
  if (!ec) samples.reserve(static_cast<size_t>(std::max<uintmax_t>(bytes / 100, 16)));  // rows are ~120 bytes
  Status s = d.readNumericTable(d.imu_csv, ',', TimeFormat::kNanoseconds, 6, d.imu_rows_read,
                                [&samples](Timestamp t, const double* v, int) {
                                  ImuSample m;
                                  m.t_ns = t;
                                  m.gyro = Eigen::Vector3d(v[0], v[1], v[2]);
                                  m.acc = Eigen::Vector3d(v[3], v[4], v[5]);
                                  samples.push_back(m);
                                });
  if (!s.ok()) return s;
  samples.shrink_to_fit();
  d.checkImuGaps(d.imu->rate_hz);
  return Status::Ok();
}

Status openRange(DatasetReader::Impl& d, const fs::path& dir) {
  const fs::path csv = dir / "data.csv";
  if (Status s = requireFile(csv, "range data file"); !s.ok()) return s;
  RangeCalibration calib;
  calib.name = dir.filename().string();
  if (isFile(dir / "sensor.yaml")) {
    auto c = readRangeSensorYaml((dir / "sensor.yaml").string(), calib);
    if (!c.ok()) return c.status();
    calib = *c;
  }
  d.range = calib;
  d.range_csv = csv.string();
  auto& samples = d.range_samples;
  return d.readNumericTable(d.range_csv, ',', TimeFormat::kNanoseconds, 1, d.range_rows_read,
                            [&samples](Timestamp t, const double* v, int) {
                              samples.push_back(RangeSample{t, v[0]});
                            });
}

Status openImageFolder(DatasetReader::Impl& d, const fs::path& dir, const char* what, ImageIndex& index) {
  const fs::path csv = dir / "data.csv";
  if (Status s = requireFile(csv, what); !s.ok()) return s;
  if (d.options.check_image_files && !isDir(dir / "data")) {
    return Status::Errorf("{}: missing image folder (data.csv lists its files)", (dir / "data").string());
  }
  index.name = dir.filename().string();
  index.csv_path = csv.string();
  index.dir = (dir / "data").string() + "/";
  return d.readImageIndex(index, ',', TimeFormat::kNanoseconds);
}

}  // namespace

bool isEurocFolder(const std::string& path) { return findMav0(path).ok(); }

Result<DatasetReader> openEuroc(const std::string& path, const DatasetOptions& options,
                                const std::string& logger_name) {
  if (Status s = validateOptions(options); !s.ok()) return s.withContext("dataset options");
  auto mav0 = findMav0(path);
  if (!mav0.ok()) return mav0.status();
  auto d = std::make_unique<DatasetReader::Impl>();
  d->format = "euroc";
  d->root = mav0->string();
  d->options = options;
  d->logger = getLogger(logger_name);

  std::vector<std::pair<int, fs::path>> cams, depths;
  bool has_imu = false, has_range = false;
  auto subs = listSubfolders(*mav0);
  if (!subs.ok()) return subs.status();
  for (const auto& sub : *subs) {
    const std::string name = sub.filename().string();
    if (int n = folderNumber(name, "cam"); n >= 0) cams.emplace_back(n, sub);
    if (int n = folderNumber(name, "depth"); n >= 0) depths.emplace_back(n, sub);
    if (name == "imu0") has_imu = true;
    if (name == "range0") has_range = true;
    for (const char* gt : {"state_groundtruth_estimate0", "vicon0", "leica0", "mocap0"}) {
      if (name == gt && isFile(sub / "data.csv")) {
        d->ground_truth.push_back(GroundTruthSource{name, (sub / "data.csv").string(), "euroc-csv"});
      }
    }
  }
  std::sort(cams.begin(), cams.end());
  std::sort(depths.begin(), depths.end());
  std::sort(d->ground_truth.begin(), d->ground_truth.end(),
            [](const GroundTruthSource& a, const GroundTruthSource& b) { return a.name < b.name; });

  if (!options.cameras.empty()) {
    for (const auto& want : options.cameras) {
      if (std::none_of(cams.begin(), cams.end(),
                       [&](const auto& c) { return c.second.filename() == want; })) {
        return Status::Errorf("{}: option dataset.cameras names '{}', which is not a camera folder here",
                              d->root, want);
      }
    }
    cams.erase(std::remove_if(cams.begin(), cams.end(),
                              [&](const auto& c) {
                                return std::find(options.cameras.begin(), options.cameras.end(),
                                                 c.second.filename().string()) == options.cameras.end();
                              }),
               cams.end());
  }
  if (cams.empty() && !has_imu)
    return Status::Errorf("{}: no camera (camN/) and no IMU (imu0/) folder", d->root);
  if (!has_imu && options.require_imu) {
    return Status::Errorf("{}: no imu0/ folder (set dataset.require_imu: false to read cameras only)",
                          d->root);
  }

  if (has_imu && options.use_imu) {
    if (Status s = openImu(*d, *mav0 / "imu0"); !s.ok()) return s;
  }
  for (const auto& [n, dir] : cams) {
    const fs::path yaml = dir / "sensor.yaml";
    if (Status s = requireFile(yaml, "camera calibration (sensor.yaml)"); !s.ok()) return s;
    auto calib = readCameraSensorYaml(yaml.string(), dir.filename().string());
    if (!calib.ok()) return calib.status();
    ImageIndex index;
    index.expect_width = calib->width;
    index.expect_height = calib->height;
    if (Status s = openImageFolder(*d, dir, "camera data file", index); !s.ok()) return s;
    d->cameras.push_back(*calib);
    d->cam_streams.push_back(std::move(index));
  }
  if (options.use_depth) {
    for (const auto& [n, dir] : depths) {
      DepthCalibration calib;
      calib.name = dir.filename().string();
      calib.camera_index = n;
      calib.scale_m = options.depth_scale;
      if (isFile(dir / "sensor.yaml")) {
        auto c = readDepthSensorYaml((dir / "sensor.yaml").string(), calib);
        if (!c.ok()) return c.status();
        calib = *c;
      }
      ImageIndex index;
      index.depth_scale = calib.scale_m;
      // Map the registered camera's folder number to its index in cameras().
      const std::string cam_name = "cam" + std::to_string(calib.camera_index);
      calib.camera_index = -1;
      for (size_t i = 0; i < d->cameras.size(); ++i) {
        if (d->cameras[i].name == cam_name) {
          calib.camera_index = static_cast<int>(i);
          index.expect_width = d->cameras[i].width;
          index.expect_height = d->cameras[i].height;
        }
      }
      if (Status s = openImageFolder(*d, dir, "depth data file", index); !s.ok()) return s;
      d->depth_cams.push_back(calib);
      d->depth_streams.push_back(std::move(index));
    }
  }
  if (has_range && options.use_range) {
    if (Status s = openRange(*d, *mav0 / "range0"); !s.ok()) return s;
  }
  return DatasetReader(std::move(d));
}

}  // namespace msvio
