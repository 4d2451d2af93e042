#include "msvio/io/rig_io.h"

#include <fmt/format.h>

#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "image_file.h"
#include "msvio/io/sensor_yaml.h"
#include "yaml_util.h"

namespace msvio {

using io_detail::readDouble;
using io_detail::readDoubleList;
using io_detail::readString;
using io_detail::where;

Rig rigFromDataset(const DatasetReader& reader) {
  Rig rig;
  rig.cameras = reader.cameras();
  if (reader.imu()) {
    rig.imu = *reader.imu();
    rig.imu_source = reader.root() + "/" + rig.imu.name + "/sensor.yaml";
  }
  for (const DepthCalibration& d : reader.depthCameras()) {
    if (d.camera_index >= 0) rig.depth.push_back(d);  // -1: its camera was not read
  }
  rig.rangefinder = reader.rangefinder();
  return rig;
}

namespace {

/// A 4x4 transform written as 4 rows of 4 numbers (Kalibr), as a Pose.
Status readRowsPose(const YAML::Node& map, const char* key, const std::string& file, bool required, Pose& out) {
  const YAML::Node n = map[key];
  if (!n.IsDefined()) {
    return required ? Status::Errorf("{}: required key '{}' is missing", where(file, map), key) : Status::Ok();
  }
  auto bad = [&](const std::string& what) {
    return Status::Errorf("{}: key '{}': {}", where(file, n), key, what);
  };
  if (!n.IsSequence() || n.size() != 4) return bad("expected 4 rows of 4 numbers, got " + io_detail::describeNode(n));
  Eigen::Matrix4d T;
  for (size_t r = 0; r < 4; ++r) {
    if (!n[r].IsSequence() || n[r].size() != 4) return bad(fmt::format("row {}: expected 4 numbers", r));
    for (size_t c = 0; c < 4; ++c) {
      double v = 0;
      if (!io_detail::decodeDouble(n[r][c], v) || !std::isfinite(v)) {
        return bad(fmt::format("row {} element {}: expected a finite number", r, c));
      }
      T(static_cast<int>(r), static_cast<int>(c)) = v;
    }
  }
  auto pose = poseFromMatrix4(T);
  if (!pose.ok()) return bad(pose.status().message());
  out = *pose;
  return Status::Ok();
}

Status positive(const YAML::Node& map, const char* key, const std::string& file, double v) {
  if (v > 0) return Status::Ok();
  return Status::Errorf("{}: key '{}': value {} must be > 0", where(file, map[key]), key, v);
}

/// One camN map of a camchain; T_ic is its pose in the IMU frame.
Status readKalibrCamera(const YAML::Node& m, const std::string& file, const std::string& name, CameraCalibration& c,
                        Pose& T_ic) {
  c = CameraCalibration();
  c.name = name;
  std::string model = "pinhole";
  if (Status s = readString(m, "camera_model", file, false, model); !s.ok()) return s;
  if (model != "pinhole") {
    return Status::Errorf("{}: key '{}.camera_model': unsupported model '{}' (msvio supports 'pinhole')",
                          where(file, m["camera_model"]), name, model);
  }
  std::vector<double> k;
  if (Status s = readDoubleList(m, "intrinsics", file, true, 4, k); !s.ok()) return s;
  if (!(k[0] > 0 && k[1] > 0)) {
    return Status::Errorf("{}: key '{}.intrinsics': focal lengths must be > 0, got {}, {}",
                          where(file, m["intrinsics"]), name, k[0], k[1]);
  }
  c.fx = k[0];
  c.fy = k[1];
  c.cx = k[2];
  c.cy = k[3];
  std::vector<double> res;
  if (Status s = readDoubleList(m, "resolution", file, true, 2, res); !s.ok()) return s;
  if (res[0] != std::floor(res[0]) || res[1] != std::floor(res[1]) || res[0] < 1 || res[1] < 1 || res[0] > 1e6 ||
      res[1] > 1e6) {
    return Status::Errorf("{}: key '{}.resolution': expected two positive integers [width, height]",
                          where(file, m["resolution"]), name);
  }
  c.width = static_cast<int>(res[0]);
  c.height = static_cast<int>(res[1]);
  std::string dist = "none";
  if (Status s = readString(m, "distortion_model", file, false, dist); !s.ok()) return s;
  if (!parseDistortionModel(dist, c.distortion)) {
    return Status::Errorf("{}: key '{}.distortion_model': unsupported model '{}' (radtan, equidistant or none)",
                          where(file, m["distortion_model"]), name, dist);
  }
  if (Status s = readDoubleList(m, "distortion_coeffs", file, c.distortion != DistortionModel::kNone,
                                c.distortion == DistortionModel::kNone ? -1 : 4, c.distortion_coeffs);
      !s.ok()) {
    return s;
  }
  if (c.distortion == DistortionModel::kNone) c.distortion_coeffs.clear();
  if (Status s = readDouble(m, "rate_hz", file, false, c.rate_hz); !s.ok()) return s;
  if (Status s = positive(m, "rate_hz", file, c.rate_hz); !s.ok()) return s;
  Pose T_ci;
  if (Status s = readRowsPose(m, "T_cam_imu", file, true, T_ci); !s.ok()) return s;
  T_ic = T_ci.inverse();
  double shift_s = 0.0;
  if (Status s = readDouble(m, "timeshift_cam_imu", file, false, shift_s); !s.ok()) return s;
  if (!(std::abs(shift_s) < 1.0)) {
    return Status::Errorf("{}: key '{}.timeshift_cam_imu': {} s is not a plausible offset (|shift| < 1 s)",
                          where(file, m["timeshift_cam_imu"]), name, shift_s);
  }
  c.time_offset_ns = fromSec(shift_s);
  return Status::Ok();
}

Status readKalibrImu(const std::string& path, ImuCalibration& imu) {
  auto root = io_detail::loadYamlFile(path);
  if (!root.ok()) return root.status();
  if (!root->IsMap()) return Status::Errorf("{}: expected a map of IMU keys at the top level", path);
  YAML::Node m = *root;
  if ((*root)["imu0"].IsDefined()) {
    m = (*root)["imu0"];
    if (!m.IsMap()) return Status::Errorf("{}: key 'imu0': expected a map", where(path, m));
  }
  imu = ImuCalibration();
  const struct {
    const char* key;
    double* value;
  } keys[] = {{"accelerometer_noise_density", &imu.acc_noise_density},
              {"accelerometer_random_walk", &imu.acc_random_walk},
              {"gyroscope_noise_density", &imu.gyro_noise_density},
              {"gyroscope_random_walk", &imu.gyro_random_walk}};
  for (const auto& k : keys) {
    if (Status s = readDouble(m, k.key, path, true, *k.value); !s.ok()) return s;
    if (Status s = positive(m, k.key, path, *k.value); !s.ok()) return s;
  }
  if (Status s = readDouble(m, "update_rate", path, false, imu.rate_hz); !s.ok()) return s;
  if (Status s = positive(m, "update_rate", path, imu.rate_hz); !s.ok()) return s;
  Pose T_ib;
  if (Status s = readRowsPose(m, "T_i_b", path, false, T_ib); !s.ok()) return s;
  imu.T_bi = T_ib.inverse();
  return Status::Ok();
}

}  // namespace

Result<Rig> readKalibrRig(const std::string& camchain_path, const std::string& imu_path) {
  Rig rig;
  if (!imu_path.empty()) {
    if (Status s = readKalibrImu(imu_path, rig.imu); !s.ok()) return s;
    rig.imu_source = imu_path;
  }
  auto root = io_detail::loadYamlFile(camchain_path);
  if (!root.ok()) return root.status();
  if (!root->IsMap()) return Status::Errorf("{}: expected a map cam0, cam1, ... at the top level", camchain_path);
  for (int k = 0;; ++k) {
    const std::string name = "cam" + std::to_string(k);
    const YAML::Node m = (*root)[name];
    if (!m.IsDefined()) break;
    if (!m.IsMap()) return Status::Errorf("{}: key '{}': expected a map of camera keys", where(camchain_path, m), name);
    CameraCalibration c;
    Pose T_ic;
    if (Status s = readKalibrCamera(m, camchain_path, name, c, T_ic); !s.ok()) return s;
    c.T_bc = rig.imu.T_bi * T_ic;  // Kalibr gives the camera in the IMU frame
    rig.cameras.push_back(std::move(c));
  }
  if (rig.cameras.empty()) return Status::Errorf("{}: no camera (expected keys cam0, cam1, ...)", camchain_path);
  if (Status s = rig.validate(); !s.ok()) return s.withContext(camchain_path);
  return rig;
}

Status attachCameraMasks(Rig& rig, const std::vector<std::string>& files) {
  if (files.size() > rig.cameras.size()) {
    return Status::Errorf("dataset.masks: {} masks for {} camera(s)", files.size(), rig.cameras.size());
  }
  rig.masks.assign(rig.cameras.size(), cv::Mat());
  io_detail::ImageLoader loader;
  for (size_t k = 0; k < files.size(); ++k) {
    if (files[k].empty()) continue;
    const CameraCalibration& cam = rig.cameras[k];
    cv::Mat img;
    const std::string why =
        loader.load(files[k], {cam.width, cam.height, fmt::format("camera {}", k)}, cv::IMREAD_GRAYSCALE, img);
    if (!why.empty()) return Status::Errorf("dataset.masks: image {} {}", files[k], why);
    if (img.cols != cam.width || img.rows != cam.height) {
      return Status::Errorf("dataset.masks: image {} is {}x{} but camera {} is {}x{}", files[k], img.cols, img.rows,
                            k, cam.width, cam.height);
    }
    cv::Mat mask = img > 0;  // CV_8UC1, 255 where allowed
    if (cv::countNonZero(mask) == 0) {
      return Status::Errorf("dataset.masks: image {} allows no pixel of camera {} (all zero)", files[k], k);
    }
    rig.masks[k] = mask;
  }
  return Status::Ok();
}

}  // namespace msvio
