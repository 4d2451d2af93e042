#include "msvio/io/sensor_yaml.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "yaml_util.h"

namespace msvio {

namespace fs = std::filesystem;
using io_detail::readDouble;
using io_detail::readDoubleList;
using io_detail::readInt;
using io_detail::readMatrix4;
using io_detail::readString;
using io_detail::where;

namespace {

std::string folderName(const std::string& path) { return fs::path(path).parent_path().filename().string(); }

/// Loads the file and checks that its top level is a map whose sensor_type (if present) is `type`.
Result<YAML::Node> loadSensorYaml(const std::string& path, const char* type) {
  auto root = io_detail::loadYamlFile(path);
  if (!root.ok()) return root.status();
  if (!root->IsMap()) return Status::Errorf("{}: expected a map of sensor keys at the top level", path);
  std::string sensor_type;
  if (Status s = readString(*root, "sensor_type", path, false, sensor_type); !s.ok()) return s;
  if (!sensor_type.empty() && sensor_type != type) {
    return Status::Errorf("{}: key 'sensor_type': expected '{}', got '{}'",
                          where(path, (*root)["sensor_type"]), type, sensor_type);
  }
  return root;
}

Status readPoseKey(const YAML::Node& root, const char* key, const std::string& path, bool required,
                   Pose& out) {
  const YAML::Node n = root[key];
  if (!n.IsDefined()) {
    return required ? Status::Errorf("{}: required key '{}' is missing", path, key) : Status::Ok();
  }
  Eigen::Matrix4d T;
  if (Status s = readMatrix4(root, key, path, required, T); !s.ok()) return s;
  auto pose = poseFromMatrix4(T);
  if (!pose.ok()) return Status::Errorf("{}: key '{}': {}", where(path, n), key, pose.status().message());
  out = *pose;
  return Status::Ok();
}

Status requirePositive(const YAML::Node& root, const char* key, const std::string& path, double v) {
  if (v > 0) return Status::Ok();
  return Status::Errorf("{}: key '{}': value {} must be > 0", where(path, root[key]), key, v);
}

/// Full-precision, round-trip number text (shortest representation that reads back exactly).
std::string num(double x) { return fmt::format("{}", x); }

std::string matrixYaml(const Pose& T) {
  const Eigen::Matrix4d M = T.matrix();
  std::string s = "T_BS:\n  cols: 4\n  rows: 4\n  data: [";
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      s += num(M(r, c));
      if (r != 3 || c != 3) s += ", ";
    }
    if (r != 3) s += "\n         ";
  }
  s += "]\n";
  return s;
}

Status writeText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return Status::Errorf("{}: cannot open file for writing", path);
  out << text;
  out.close();
  if (!out) return Status::Errorf("{}: write error", path);
  return Status::Ok();
}

}  // namespace

const char* distortionModelName(DistortionModel model) {
  switch (model) {
    case DistortionModel::kRadialTangential:
      return "radial-tangential";
    case DistortionModel::kEquidistant:
      return "equidistant";
    default:
      return "none";
  }
}

bool parseDistortionModel(const std::string& name, DistortionModel& model) {
  if (name == "radial-tangential" || name == "radtan") {
    model = DistortionModel::kRadialTangential;
  } else if (name == "equidistant" || name == "fisheye") {
    model = DistortionModel::kEquidistant;
  } else if (name == "none" || name == "pinhole") {
    model = DistortionModel::kNone;
  } else {
    return false;
  }
  return true;
}

Result<Pose> poseFromMatrix4(const Eigen::Matrix4d& T, double tol) {
  const Eigen::RowVector4d last = T.row(3);
  if ((last - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > tol) {
    return Status::Errorf("last row must be [0, 0, 0, 1], got [{}, {}, {}, {}]", last(0), last(1), last(2),
                          last(3));
  }
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  const double ortho = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (ortho > tol || R.determinant() <= 0) {
    return Status::Errorf("rotation block is not a rotation (max |R^T R - I| = {:.3g}, det = {:.6g})", ortho,
                          R.determinant());
  }
  return Pose::fromMatrix(T);
}

Result<CameraCalibration> readCameraSensorYaml(const std::string& path, const std::string& name) {
  auto loaded = loadSensorYaml(path, "camera");
  if (!loaded.ok()) return loaded.status();
  const YAML::Node& root = *loaded;
  CameraCalibration c;
  c.name = name.empty() ? folderName(path) : name;
  if (Status s = readPoseKey(root, "T_BS", path, true, c.T_bc); !s.ok()) return s;
  if (Status s = readDouble(root, "rate_hz", path, false, c.rate_hz); !s.ok()) return s;
  if (Status s = requirePositive(root, "rate_hz", path, c.rate_hz); !s.ok()) return s;

  std::vector<double> res;
  if (Status s = readDoubleList(root, "resolution", path, true, 2, res); !s.ok()) return s;
  if (res[0] != std::floor(res[0]) || res[1] != std::floor(res[1]) || res[0] < 1 || res[1] < 1 ||
      res[0] > 1e6 || res[1] > 1e6) {
    return Status::Errorf(
        "{}: key 'resolution': expected two positive integers [width, height], got [{}, {}]",
        where(path, root["resolution"]), res[0], res[1]);
  }
  c.width = static_cast<int>(res[0]);
  c.height = static_cast<int>(res[1]);

  std::string model = "pinhole";
  if (Status s = readString(root, "camera_model", path, false, model); !s.ok()) return s;
  if (model != "pinhole") {
    return Status::Errorf("{}: key 'camera_model': unsupported model '{}' (msvio supports 'pinhole')",
                          where(path, root["camera_model"]), model);
  }
  std::vector<double> k;
  if (Status s = readDoubleList(root, "intrinsics", path, true, 4, k); !s.ok()) return s;
  if (!(k[0] > 0 && k[1] > 0)) {
    return Status::Errorf("{}: key 'intrinsics': focal lengths fu, fv must be > 0, got {}, {}",
                          where(path, root["intrinsics"]), k[0], k[1]);
  }
  c.fx = k[0];
  c.fy = k[1];
  c.cx = k[2];
  c.cy = k[3];

  std::string dist = "none";
  if (Status s = readString(root, "distortion_model", path, false, dist); !s.ok()) return s;
  if (!parseDistortionModel(dist, c.distortion)) {
    return Status::Errorf(
        "{}: key 'distortion_model': unknown model '{}' (expected radial-tangential, radtan, "
        "equidistant or none)",
        where(path, root["distortion_model"]), dist);
  }
  const int n_coeffs = c.distortion == DistortionModel::kNone ? -1 : 4;
  if (Status s = readDoubleList(root, "distortion_coefficients", path, c.distortion != DistortionModel::kNone,
                                n_coeffs, c.distortion_coeffs);
      !s.ok()) {
    return s;
  }
  if (c.distortion == DistortionModel::kNone) {
    // EuRoC-style files for undistorted cameras often list [0, 0, 0, 0]: accept all-zero lists.
    for (double d : c.distortion_coeffs) {
      if (d != 0.0) {
        return Status::Errorf(
            "{}: key 'distortion_coefficients': model 'none' takes no (or only zero) coefficients",
            where(path, root["distortion_coefficients"]));
      }
    }
    c.distortion_coeffs.clear();
  }

  long long offset_ns = 0;
  if (root["time_offset_ns"].IsDefined()) {
    if (Status s = readInt(root, "time_offset_ns", path, true, offset_ns); !s.ok()) return s;
  } else if (root["timeshift_cam_imu"].IsDefined()) {
    double shift_s = 0;
    if (Status s = readDouble(root, "timeshift_cam_imu", path, true, shift_s); !s.ok()) return s;
    offset_ns = fromSec(shift_s);
  }
  c.time_offset_ns = offset_ns;
  return c;
}

Result<ImuCalibration> readImuSensorYaml(const std::string& path, const std::string& name) {
  auto loaded = loadSensorYaml(path, "imu");
  if (!loaded.ok()) return loaded.status();
  const YAML::Node& root = *loaded;
  ImuCalibration c;
  c.name = name.empty() ? folderName(path) : name;
  if (Status s = readPoseKey(root, "T_BS", path, false, c.T_bi); !s.ok()) return s;
  struct Key {
    const char* key;
    double* value;
  };
  const Key keys[] = {{"gyroscope_noise_density", &c.gyro_noise_density},
                      {"gyroscope_random_walk", &c.gyro_random_walk},
                      {"accelerometer_noise_density", &c.acc_noise_density},
                      {"accelerometer_random_walk", &c.acc_random_walk},
                      {"rate_hz", &c.rate_hz}};
  for (const Key& k : keys) {
    if (Status s = readDouble(root, k.key, path, true, *k.value); !s.ok()) return s;
    if (Status s = requirePositive(root, k.key, path, *k.value); !s.ok()) return s;
  }
  return c;
}

Result<DepthCalibration> readDepthSensorYaml(const std::string& path, const DepthCalibration& defaults) {
  auto loaded = loadSensorYaml(path, "depth");
  if (!loaded.ok()) return loaded.status();
  const YAML::Node& root = *loaded;
  DepthCalibration c = defaults;
  if (Status s = readDouble(root, "depth_scale", path, false, c.scale_m); !s.ok()) return s;
  if (Status s = requirePositive(root, "depth_scale", path, c.scale_m); !s.ok()) return s;
  if (Status s = readDouble(root, "min_range", path, false, c.min_range_m); !s.ok()) return s;
  if (Status s = readDouble(root, "max_range", path, false, c.max_range_m); !s.ok()) return s;
  if (!(c.min_range_m >= 0 && c.max_range_m > c.min_range_m)) {
    return Status::Errorf("{}: keys 'min_range', 'max_range': need 0 <= min_range < max_range, got {}, {}",
                          path, c.min_range_m, c.max_range_m);
  }
  long long cam = c.camera_index;
  if (Status s = readInt(root, "camera_index", path, false, cam); !s.ok()) return s;
  if (cam < 0 || cam > 1000) {
    return Status::Errorf("{}: key 'camera_index': expected a camera number >= 0, got {}",
                          where(path, root["camera_index"]), cam);
  }
  c.camera_index = static_cast<int>(cam);
  return c;
}

Result<RangeCalibration> readRangeSensorYaml(const std::string& path, const RangeCalibration& defaults) {
  auto loaded = loadSensorYaml(path, "range");
  if (!loaded.ok()) return loaded.status();
  const YAML::Node& root = *loaded;
  RangeCalibration c = defaults;
  if (Status s = readPoseKey(root, "T_BS", path, false, c.T_br); !s.ok()) return s;
  if (Status s = readDouble(root, "max_range", path, false, c.max_range_m); !s.ok()) return s;
  if (Status s = requirePositive(root, "max_range", path, c.max_range_m); !s.ok()) return s;
  if (Status s = readDouble(root, "noise_std", path, false, c.noise_std_m); !s.ok()) return s;
  if (Status s = requirePositive(root, "noise_std", path, c.noise_std_m); !s.ok()) return s;
  return c;
}

std::string cameraSensorYamlString(const CameraCalibration& c) {
  std::string s = "%YAML:1.0\n# General sensor definitions (written by msvio).\nsensor_type: camera\n";
  s += fmt::format("comment: {}\n\n# Sensor extrinsics wrt. the body-frame.\n", c.name);
  s += matrixYaml(c.T_bc);
  s += "\n# Camera specific definitions.\n";
  s += fmt::format("rate_hz: {}\n", num(c.rate_hz));
  s += fmt::format("resolution: [{}, {}]\n", c.width, c.height);
  s += "camera_model: pinhole\n";
  s += fmt::format("intrinsics: [{}, {}, {}, {}] #fu, fv, cu, cv\n", num(c.fx), num(c.fy), num(c.cx),
                   num(c.cy));
  s += fmt::format("distortion_model: {}\n", distortionModelName(c.distortion));
  s += "distortion_coefficients: [";
  for (size_t i = 0; i < c.distortion_coeffs.size(); ++i) {
    s += (i ? ", " : "") + num(c.distortion_coeffs[i]);
  }
  s += "]\n";
  s += fmt::format("# msvio: t_imu = t_cam + time_offset_ns\ntime_offset_ns: {}\n", c.time_offset_ns);
  return s;
}

std::string imuSensorYamlString(const ImuCalibration& c) {
  std::string s = "%YAML:1.0\n# IMU sensor definitions (written by msvio).\nsensor_type: imu\n";
  s += fmt::format("comment: {}\n\n# Sensor extrinsics wrt. the body-frame.\n", c.name);
  s += matrixYaml(c.T_bi);
  s += fmt::format("rate_hz: {}\n\n# inertial sensor noise model parameters (static)\n", num(c.rate_hz));
  s += fmt::format("gyroscope_noise_density: {}     # [ rad / s / sqrt(Hz) ]\n", num(c.gyro_noise_density));
  s += fmt::format("gyroscope_random_walk: {}       # [ rad / s^2 / sqrt(Hz) ]\n", num(c.gyro_random_walk));
  s += fmt::format("accelerometer_noise_density: {}  # [ m / s^2 / sqrt(Hz) ]\n", num(c.acc_noise_density));
  s += fmt::format("accelerometer_random_walk: {}    # [ m / s^3 / sqrt(Hz) ]\n", num(c.acc_random_walk));
  return s;
}

Status writeCameraSensorYaml(const std::string& path, const CameraCalibration& calib) {
  return writeText(path, cameraSensorYamlString(calib));
}

Status writeImuSensorYaml(const std::string& path, const ImuCalibration& calib) {
  return writeText(path, imuSensorYamlString(calib));
}

}  // namespace msvio
