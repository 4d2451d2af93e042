#include "msvio/sim/scenario.h"

#include <cmath>
#include <filesystem>

#include "msvio/core/so3.h"
#include "msvio/io/config.h"
#include "msvio/io/sensor_yaml.h"
#include "msvio/io/trajectory_io.h"
#include "msvio/sim/random.h"

namespace msvio::sim {
namespace fs = std::filesystem;

namespace {

/// R_bc presets for a body with x forward, y left, z up (docs/sim.md).
Eigen::Matrix3d presetRotation(const std::string& o) {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  if (o == "forward") {  // camera z → body x, image right → body −y, image down → body −z
    R.col(0) = -Eigen::Vector3d::UnitY();
    R.col(1) = -Eigen::Vector3d::UnitZ();
    R.col(2) = Eigen::Vector3d::UnitX();
  } else if (o == "down") {  // camera z → body −z, image up → body x
    R.col(0) = -Eigen::Vector3d::UnitY();
    R.col(1) = -Eigen::Vector3d::UnitX();
    R.col(2) = -Eigen::Vector3d::UnitZ();
  } else if (o == "up") {
    R.col(0) = -Eigen::Vector3d::UnitY();
    R.col(1) = Eigen::Vector3d::UnitX();
    R.col(2) = Eigen::Vector3d::UnitZ();
  } else if (o == "backward") {
    R.col(0) = Eigen::Vector3d::UnitY();
    R.col(1) = -Eigen::Vector3d::UnitZ();
    R.col(2) = -Eigen::Vector3d::UnitX();
  }
  return R;
}

Eigen::Matrix3d rpyRotation(const Eigen::Vector3d& rpy) {
  ChannelDerivs e;
  e.d0 = rpy;
  Eigen::Matrix3d R;
  eulerZyxToRotation(e, &R, nullptr, nullptr);
  return R;
}

/// A path as given if it exists from the working directory, else relative to `base`.
std::string resolvePath(const std::string& p, const fs::path& base) {
  if (p.empty() || fs::path(p).is_absolute() || fs::exists(p)) return p;
  return (base / p).string();
}

/// Recorded trajectory: Gaussian-kernel smoothing of position and unwrapped ZYX Euler angles
/// onto knots every `dt` seconds (σ = dt / 2), then C2 quintic splines through the knots.
Result<std::unique_ptr<SimTrajectory>> recordedTrajectory(const std::string& file, double dt,
                                                          double duration_s) {
  io::ReadReport report;
  auto gt = io::readGroundTruth(file, &report);
  if (!gt.ok()) return gt.status().withContext("trajectory 'recorded'");
  const Trajectory& poses = gt->poses;
  if (poses.size() < 4) return Status::Errorf("trajectory file '{}' has fewer than 4 poses", file);
  const Timestamp t0 = poses.front().t_ns;
  std::vector<double> ts(poses.size());
  std::vector<Eigen::Matrix<double, 6, 1>> x(poses.size());
  for (size_t i = 0; i < poses.size(); ++i) {
    ts[i] = toSec(poses[i].t_ns - t0);
    const Eigen::Matrix3d R = poses[i].pose.R();
    // ZYX Euler: R = Rz(ψ) Ry(θ) Rx(φ).
    const double yaw = std::atan2(R(1, 0), R(0, 0));
    const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
    const double roll = std::atan2(R(2, 1), R(2, 2));
    x[i] << poses[i].pose.p, roll, pitch, yaw;
    if (i > 0) {
      for (int k = 3; k < 6; ++k) x[i][k] = x[i - 1][k] + wrapAngle(x[i][k] - x[i - 1][k]);
    }
  }
  const double t_end = std::min(ts.back(), duration_s);
  const int m = std::max(2, static_cast<int>(std::floor(t_end / dt)) + 1);
  std::vector<double> knots(m);
  std::vector<std::vector<double>> y(6, std::vector<double>(m));
  const double sigma = 0.5 * dt;
  size_t lo = 0;
  for (int j = 0; j < m; ++j) {
    const double tj = t_end * j / (m - 1);
    knots[j] = tj;
    while (lo < ts.size() && ts[lo] < tj - 3 * sigma) ++lo;
    Eigen::Matrix<double, 6, 1> acc = Eigen::Matrix<double, 6, 1>::Zero();
    double wsum = 0;
    for (size_t i = lo; i < ts.size() && ts[i] <= tj + 3 * sigma; ++i) {
      const double w = std::exp(-0.5 * std::pow((ts[i] - tj) / sigma, 2));
      acc += w * x[i];
      wsum += w;
    }
    if (wsum <= 0) return Status::Errorf("trajectory file '{}': gap in the poses around t = {} s", file, tj);
    for (int k = 0; k < 6; ++k) y[k][j] = acc[k] / wsum;
  }
  std::vector<QuinticSpline1D> ch;
  for (int k = 0; k < 6; ++k) ch.push_back(QuinticSpline1D::fromSamples(knots, y[k], false));
  return std::unique_ptr<SimTrajectory>(std::make_unique<SplineTrajectory>(std::move(ch)));
}

}  // namespace

Status ScenarioOptions::validate() const {
  const double samples = imu.rate_hz * duration_s;
  if (samples > kMaxImuSamples) {
    return Status::Errorf(
        "imu.rate_hz x duration_s = {} x {} s asks for {:.3g} IMU samples, more than {:.0e}", imu.rate_hz,
        duration_s, samples, kMaxImuSamples);
  }
  return Status::Ok();
}

Status TrajectorySpec::validate() const {
  if (type == "waypoints" && (waypoints.size() % 6 != 0 || waypoints.size() < 12)) {
    return Status::Error("waypoints must list t, x, y, z, yaw, stop for at least 2 waypoints");
  }
  if (type == "recorded" && file.empty()) return Status::Error("trajectory 'recorded' needs 'file'");
  return Status::Ok();
}

Result<CameraCalibration> CameraSpec::calibration(int index) const {
  CameraCalibration c;
  c.name = name.empty() ? "cam" + std::to_string(index) : name;
  c.width = width;
  c.height = height;
  c.fx = fx;
  c.fy = fy;
  c.cx = cx;
  c.cy = cy;
  if (!parseDistortionModel(distortion_model, c.distortion)) {
    return Status::Errorf("camera '{}': unknown distortion_model '{}'", c.name, distortion_model);
  }
  c.distortion_coeffs = distortion_coeffs;
  if (c.distortion == DistortionModel::kNone) c.distortion_coeffs.clear();
  c.T_bc = Pose(Eigen::Quaterniond(presetRotation(orientation) * rpyRotation(rpy_bc)).normalized(), p_bc);
  c.rate_hz = rate_hz;
  c.time_offset_ns = fromSec(time_offset_s);
  auto cam = Camera::create(c);
  if (!cam.ok()) return cam.status().withContext("camera '" + c.name + "'");
  return c;
}

Result<CameraCalibration> CameraSpec::nominalCalibration(int index, uint64_t seed) const {
  auto c = calibration(index);
  if (!c.ok() || !calibration_error.any()) return c;
  const CalibrationErrorSpec& e = calibration_error;
  // Random directions: normalized N(0, I) draws, axis first, from a stream of their own.
  Rng rng(mixSeed(seed ^ (0xCA11B7A7ULL + 0x10001ULL * static_cast<uint64_t>(index))));
  auto direction = [&rng](const Eigen::Vector3d& given) -> Eigen::Vector3d {
    Eigen::Vector3d d(rng.normal(), rng.normal(), rng.normal());
    if (given.norm() > 0.0) d = given;
    return d.normalized();
  };
  const Eigen::Vector3d axis = direction(e.rotation_axis);
  const Eigen::Vector3d dir = direction(e.translation_dir);
  const Eigen::Quaterniond dq(Eigen::AngleAxisd(e.rotation_deg * M_PI / 180.0, axis));
  c->T_bc = Pose((dq * c->T_bc.q).normalized(), c->T_bc.p + e.translation_m * dir);
  c->time_offset_ns += fromSec(e.time_offset_s);
  return c;
}

Result<Scenario> loadScenario(const std::string& path) {
  auto root = config_detail::loadFile(path);
  if (!root.ok()) return root.status();
  if (!root->IsMap()) return Status::Errorf("{}: a scenario file must be a map of keys", path);
  Scenario sc;
  sc.source = path;
  // The lists are read below; the file's own nodes go to loadOptions (a copy into a new map
  // would lose the keys' line numbers in "unknown key" errors).
  if (Status s = loadOptions(*root, sc.opts, path, {"cameras", "depth"}); !s.ok()) return s;
  auto loadList = [&](const char* key, auto& out) -> Status {
    const YAML::Node list = (*root)[key];
    if (!list.IsDefined() || list.IsNull()) return Status::Ok();
    if (!list.IsSequence()) {
      return Status::Errorf("{}: key '{}': expected a list", config_detail::where(path, list), key);
    }
    for (size_t i = 0; i < list.size(); ++i) {
      typename std::decay_t<decltype(out)>::value_type item;
      if (Status s = loadOptions(list[i], item, path); !s.ok()) {
        return s.withContext(std::string(key) + "[" + std::to_string(i) + "]");
      }
      out.push_back(item);
    }
    return Status::Ok();
  };
  if (Status s = loadList("cameras", sc.cameras); !s.ok()) return s;
  if (Status s = loadList("depth", sc.depth); !s.ok()) return s;
  for (size_t i = 0; i < sc.cameras.size(); ++i) {
    auto c = sc.cameras[i].calibration(static_cast<int>(i));
    if (!c.ok()) return c.status().withContext(fmt::format("{}: cameras[{}]", path, i));
  }
  for (size_t i = 0; i < sc.depth.size(); ++i) {
    if (sc.depth[i].camera >= static_cast<int>(sc.cameras.size())) {
      return Status::Errorf("{}: depth[{}]: key 'camera': no camera {} (scenario has {})", path, i,
                            sc.depth[i].camera, sc.cameras.size());
    }
    if (!(sc.depth[i].max_range > sc.depth[i].min_range)) {
      return Status::Errorf("{}: depth[{}]: max_range must exceed min_range", path, i);
    }
  }
  // Relative file names: from the working directory if they exist there, else from the
  // scenario's folder.
  const fs::path base = fs::path(path).parent_path();
  for (TextureSpec* t : {&sc.opts.scene.floor, &sc.opts.scene.walls, &sc.opts.scene.ceiling,
                         &sc.opts.scene.clutter, &sc.opts.scene.backdrop}) {
    t->file = resolvePath(t->file, base);
  }
  for (CameraSpec& c : sc.cameras) c.render.mask_file = resolvePath(c.render.mask_file, base);
  sc.opts.trajectory.file = resolvePath(sc.opts.trajectory.file, base);
  sc.opts.imu.recorded = resolvePath(sc.opts.imu.recorded, base);
  return sc;
}

Result<std::unique_ptr<SimTrajectory>> buildTrajectory(const TrajectorySpec& s, double duration_s) {
  const std::string& ty = s.type;
  if (ty == "toy") return makeToyTrajectory(duration_s);
  if (ty == "circle") {
    return makeCircleTrajectory(s.center, s.radius, s.speed, duration_s, s.velocity_aligned_yaw, s.yaw,
                                s.z_amplitude, s.z_freq_hz);
  }
  if (ty == "hover") return makeHoverTrajectory(s.center, s.yaw, duration_s, s.pos_amplitude, s.att_amplitude);
  if (ty == "lissajous") {
    return makeLissajousTrajectory(s.center, s.half_extent, s.base_freq_hz, duration_s, s.yaw_amplitude,
                                   s.tilt_amplitude);
  }
  const YawMode mode = s.yaw_mode == "fixed" ? YawMode::kFixed : YawMode::kVelocityAligned;
  if (ty == "waypoints") {
    std::vector<Waypoint> w;
    for (size_t i = 0; i + 5 < s.waypoints.size(); i += 6) {
      w.push_back({s.waypoints[i], Eigen::Vector3d(s.waypoints[i + 1], s.waypoints[i + 2], s.waypoints[i + 3]),
                   s.waypoints[i + 4], s.waypoints[i + 5] != 0.0});
    }
    return makeWaypointTrajectory(w, mode, s.tilt);
  }
  if (ty == "square_stops") {
    return makeWaypointTrajectory(squareStopsWaypoints(s.center, s.side, s.segment_s, s.pause_s, s.laps, s.yaw),
                                  YawMode::kFixed, s.tilt);
  }
  if (ty == "takeoff_hover_land") {
    return makeWaypointTrajectory(
        takeoffHoverLandWaypoints(s.center, s.height, s.climb_s, s.hover_s, s.forward, s.yaw), YawMode::kFixed,
        s.tilt);
  }
  if (ty == "recorded") return recordedTrajectory(s.file, s.smoothing_s, duration_s);
  return Status::Errorf("unknown trajectory type '{}'", ty);
}

}  // namespace msvio::sim
