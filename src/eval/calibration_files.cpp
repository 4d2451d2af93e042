// compareCalibrationFiles: calibration.csv and the truths named by `msvio eval --calibration*`.
#include <algorithm>
#include <filesystem>
#include <map>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "msvio/core/so3.h"
#include "msvio/core/time.h"
#include "msvio/eval/calibration.h"
#include "msvio/io/sensor_yaml.h"

namespace msvio::eval {
namespace {

namespace fs = std::filesystem;
using TruthMap = std::map<std::string, CalibrationTruth>;

/// The cameras of calibration.csv in the order they first appear.
std::vector<std::string> camerasOf(const std::vector<io::StampedCalibration>& rows) {
  std::vector<std::string> cameras;
  for (const io::StampedCalibration& r : rows) {
    if (std::find(cameras.begin(), cameras.end(), r.camera) == cameras.end()) cameras.push_back(r.camera);
  }
  return cameras;
}

bool contains(const std::vector<std::string>& names, const std::string& name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

Result<CalibrationTruth> readTruth(const std::string& path, const std::string& camera, bool nominal) {
  Result<CameraCalibration> c = readCameraSensorYaml(path, camera);
  if (!c.ok()) return c.status().withContext("reading the calibration truth");
  return CalibrationTruth{camera, c->T_bc, toSec(c->time_offset_ns), path, nominal};
}

/// The camera a "[CAMERA=]PATH" argument names: CAMERA (text before the first '=' holding no
/// '/'), else the file's folder name, else the csv's only camera when it is the only argument.
Result<std::string> truthCamera(const std::string& arg, std::size_t num_args, const std::vector<std::string>& cameras,
                                std::string* path) {
  const std::size_t eq = arg.find('=');
  const bool named = eq != std::string::npos && arg.substr(0, eq).find('/') == std::string::npos && eq > 0;
  *path = named ? arg.substr(eq + 1) : arg;
  const std::string camera = named ? arg.substr(0, eq) : fs::path(*path).parent_path().filename().string();
  if (contains(cameras, camera)) return camera;
  if (!named && cameras.size() == 1 && num_args == 1) return cameras.front();
  return Status::Errorf("calibration truth '{}': camera '{}' is not in calibration.csv (cameras: {}){}", arg, camera,
                        fmt::join(cameras, ", "), named ? "" : "; name it: CAMERA=PATH");
}

/// The truth files named on the command line, by camera.
Result<TruthMap> truthsFromFiles(const std::vector<std::string>& args, const std::vector<std::string>& cameras) {
  TruthMap truths;
  for (const std::string& arg : args) {
    std::string path;
    Result<std::string> camera = truthCamera(arg, args.size(), cameras, &path);
    if (!camera.ok()) return camera.status();
    if (truths.count(*camera) > 0) {
      return Status::Errorf("calibration truth '{}': camera '{}' has a truth already", arg, *camera);
    }
    Result<CalibrationTruth> t = readTruth(path, *camera, false);
    if (!t.ok()) return t.status();
    truths.emplace(*camera, std::move(t).value());
  }
  return truths;
}

Result<fs::path> mav0Of(const std::string& dataset) {
  if (!fs::is_directory(dataset)) return Status::Errorf("{}: no such dataset folder", dataset);
  const fs::path mav0 = fs::path(dataset) / "mav0";
  return fs::is_directory(mav0) ? mav0 : fs::path(dataset);
}

/// mav0/<camera>/sensor_truth.yaml, else the nominal mav0/<camera>/sensor.yaml.
Result<CalibrationTruth> truthFromDataset(const fs::path& mav0, const std::string& camera) {
  const fs::path truth = mav0 / camera / "sensor_truth.yaml", nominal = mav0 / camera / "sensor.yaml";
  if (fs::exists(truth)) return readTruth(truth.string(), camera, false);
  if (fs::exists(nominal)) return readTruth(nominal.string(), camera, true);
  return Status::Errorf("{}: neither {}/sensor_truth.yaml nor {}/sensor.yaml (camera '{}' of calibration.csv)",
                        mav0.string(), camera, camera, camera);
}

/// R_bi from mav0/imu0/sensor.yaml (what the estimator's IMU frame and σ_p are), identity without it.
Result<Eigen::Matrix3d> imuRotation(const fs::path& mav0, std::vector<std::string>* notes) {
  const fs::path path = mav0 / "imu0" / "sensor.yaml";
  if (!fs::exists(path)) return Eigen::Matrix3d(Eigen::Matrix3d::Identity());
  Result<ImuCalibration> imu = readImuSensorYaml(path.string());
  if (!imu.ok()) return imu.status().withContext("reading the IMU frame");
  const double angle_deg = logQuat(imu->T_bi.q.normalized()).norm() * 180.0 / M_PI;
  if (angle_deg > 1e-9) {
    notes->push_back(fmt::format("calibration: translation errors in the IMU frame of {} (rotated {:.3f} deg from the "
                                 "body), the frame of the file's sigma_p", path.string(), angle_deg));
  }
  return Eigen::Matrix3d(imu->T_bi.q.normalized().toRotationMatrix());
}

/// Adds the dataset's truth of every camera without one; returns R_bi.
Result<Eigen::Matrix3d> addDatasetTruths(const std::string& dataset, const std::vector<std::string>& cameras,
                                         TruthMap& truths, std::vector<std::string>* notes) {
  Result<fs::path> mav0 = mav0Of(dataset);
  if (!mav0.ok()) return mav0.status();
  for (const std::string& camera : cameras) {
    if (truths.count(camera) > 0) continue;
    Result<CalibrationTruth> t = truthFromDataset(*mav0, camera);
    if (!t.ok()) return t.status();
    truths.emplace(camera, std::move(t).value());
  }
  return imuRotation(*mav0, notes);
}

}  // namespace

Result<CalibrationComparison> compareCalibrationFiles(const CalibrationInputs& in, double confidence,
                                                      std::vector<std::string>* read_warnings) {
  if (in.truth_files.empty() && in.dataset_path.empty()) {
    return Status::Errorf("{}: no calibration truth given (a truth sensor.yaml or a dataset folder)", in.csv_path);
  }
  io::ReadReport report;
  Result<std::vector<io::StampedCalibration>> rows = io::readCalibration(in.csv_path, &report);
  if (!rows.ok()) return rows.status().withContext("reading the online calibration");
  if (read_warnings != nullptr) {
    read_warnings->insert(read_warnings->end(), report.warnings.begin(), report.warnings.end());
  }
  const std::vector<std::string> cameras = camerasOf(*rows);
  Result<TruthMap> truths = truthsFromFiles(in.truth_files, cameras);
  if (!truths.ok()) return truths.status();
  CalibrationComparison out;
  out.csv_path = in.csv_path;
  Eigen::Matrix3d R_bi = Eigen::Matrix3d::Identity();
  if (!in.dataset_path.empty()) {
    Result<Eigen::Matrix3d> r = addDatasetTruths(in.dataset_path, cameras, *truths, &out.notes);
    if (!r.ok()) return r.status();
    R_bi = *r;
  }
  for (const std::string& camera : cameras) {
    const auto t = truths->find(camera);
    if (t == truths->end()) {
      out.notes.push_back(fmt::format("calibration: camera '{}' has no truth; not compared", camera));
      continue;
    }
    if (t->second.nominal) {
      out.notes.push_back(fmt::format("calibration: camera '{}' compared with the nominal {} (no sensor_truth.yaml): "
                                      "its errors are changes from the nominal value, not errors",
                                      camera, t->second.source));
    }
    Result<CameraCalibrationComparison> c = compareCameraCalibration(*rows, t->second, R_bi, confidence);
    if (!c.ok()) return c.status();
    out.cameras.push_back(std::move(c).value());
  }
  return out;
}

}  // namespace msvio::eval
