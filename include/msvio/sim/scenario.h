#pragma once
/// @file Scenario files for `msvio sim`: one YAML file describes scene, trajectory, IMU, cameras,
/// depth cameras, rangefinder and ground-truth landmarks (docs/sim.md lists every key).
///
/// Top-level keys: name, duration_s, seed, time_origin_ns, png_compression, scene (SceneSpec),
/// trajectory (TrajectorySpec), imu (ImuSimOptions), cameras (list of CameraSpec), depth (list of
/// DepthSpec), rangefinder (RangeSpec), landmarks (LandmarkSpec). Unknown keys and bad values are
/// errors "file:line: key 'k': why" (io/config.h); list items are named "cameras[i]".

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "msvio/core/params.h"
#include "msvio/core/status.h"
#include "msvio/sensors/calibration.h"
#include "msvio/sim/imu_sim.h"
#include "msvio/sim/renderer.h"
#include "msvio/sim/scene.h"
#include "msvio/sim/trajectory.h"

namespace msvio::sim {

struct TrajectorySpec {
  /// toy (thesis 5.10-5.13), circle, hover, lissajous (EuRoC-like), waypoints, square_stops (5.4.1),
  /// takeoff_hover_land, recorded (ground-truth file, smoothed).
  std::string type = "lissajous";
  Eigen::Vector3d center = Eigen::Vector3d(0, 0, 1);  ///< circle/lissajous/hover centre; square corner; takeoff ground point [m]
  double radius = 0.5;             ///< circle [m]
  double speed = 0.5;              ///< circle [m/s]
  bool velocity_aligned_yaw = true;///< circle: yaw along the tangent
  double yaw = 0.0;                ///< fixed yaw [rad]
  double z_amplitude = 0.0;        ///< circle: vertical oscillation [m]
  double z_freq_hz = 0.2;          ///< circle: vertical oscillation frequency [Hz]
  Eigen::Vector3d half_extent = Eigen::Vector3d(1.5, 1.5, 0.4);  ///< lissajous [m]
  double base_freq_hz = 0.1;       ///< lissajous [Hz]
  double yaw_amplitude = 1.0;      ///< lissajous [rad]
  double tilt_amplitude = 0.15;    ///< lissajous roll/pitch [rad]
  double pos_amplitude = 0.02;     ///< hover drift [m]
  double att_amplitude = 0.02;     ///< hover attitude wobble [rad]
  std::vector<double> waypoints;   ///< waypoints: t, x, y, z, yaw, stop(0/1) per waypoint [s, m, rad, -]
  std::string yaw_mode = "velocity_aligned";  ///< waypoints: fixed | velocity_aligned
  bool tilt = true;                ///< waypoints/square/takeoff: multirotor-like roll/pitch
  double side = 2.0;               ///< square side [m]
  double segment_s = 2.0;          ///< square: time per side [s]
  double pause_s = 0.5;            ///< square: stop duration at corners [s]
  int laps = 2;                    ///< square laps
  double height = 1.0;             ///< takeoff: hover height above the ground point [m]
  double climb_s = 2.5;            ///< takeoff: climb / descent time [s]
  double hover_s = 3.0;            ///< takeoff: hover time [s]
  double forward = 1.0;            ///< takeoff: forward excursion during the hover [m]
  std::string file;                ///< recorded: ground-truth file (EuRoC CSV or TUM)
  double smoothing_s = 0.1;        ///< recorded: knot spacing of the smoothing spline [s]

  template <class V>
  void visitFields(V& v) {
    v("type", type, "[-] trajectory kind",
      Constraint::oneOf({"toy", "circle", "hover", "lissajous", "waypoints", "square_stops",
                         "takeoff_hover_land", "recorded"}));
    v("center", center, "[m] centre / start point");
    v("radius", radius, "[m] circle radius", Constraint::positive());
    v("speed", speed, "[m/s] circle speed", Constraint::positive());
    v("velocity_aligned_yaw", velocity_aligned_yaw, "[bool] circle: yaw along the velocity");
    v("yaw", yaw, "[rad] fixed yaw");
    v("z_amplitude", z_amplitude, "[m] circle: vertical oscillation amplitude");
    v("z_freq_hz", z_freq_hz, "[Hz] circle: vertical oscillation frequency", Constraint::nonNegative());
    v("half_extent", half_extent, "[m] lissajous half extents", Constraint::nonNegative());
    v("base_freq_hz", base_freq_hz, "[Hz] lissajous base frequency", Constraint::positive());
    v("yaw_amplitude", yaw_amplitude, "[rad] lissajous yaw amplitude");
    v("tilt_amplitude", tilt_amplitude, "[rad] lissajous roll/pitch amplitude");
    v("pos_amplitude", pos_amplitude, "[m] hover drift amplitude", Constraint::nonNegative());
    v("att_amplitude", att_amplitude, "[rad] hover attitude amplitude", Constraint::nonNegative());
    v("waypoints", waypoints, "[s, m, rad, -] t, x, y, z, yaw, stop per waypoint");
    v("yaw_mode", yaw_mode, "[-] waypoints yaw", Constraint::oneOf({"fixed", "velocity_aligned"}));
    v("tilt", tilt, "[bool] multirotor-like roll/pitch from acceleration");
    v("side", side, "[m] square side", Constraint::positive());
    v("segment_s", segment_s, "[s] square: time per side", Constraint::positive());
    v("pause_s", pause_s, "[s] square: stop at corners", Constraint::nonNegative());
    v("laps", laps, "[-] square laps", Constraint::range(1, 1000));
    v("height", height, "[m] takeoff: hover height", Constraint::positive());
    v("climb_s", climb_s, "[s] takeoff: climb/descent time", Constraint::positive());
    v("hover_s", hover_s, "[s] takeoff: hover time", Constraint::nonNegative());
    v("forward", forward, "[m] takeoff: forward excursion");
    v("file", file, "[path] recorded: ground-truth file (EuRoC CSV or TUM)");
    v("smoothing_s", smoothing_s, "[s] recorded: smoothing spline knot spacing", Constraint::positive());
  }
  Status validate() const;
};

/// Error of a camera's nominal calibration (what sensor.yaml says) against the true one used to
/// render: R_bc,nom = Exp(θ a) R_bc, p_bc,nom = p_bc + t d (a, d unit vectors in the body frame),
/// time_offset_nom = time_offset + δt. The true calibration goes to camN/sensor_truth.yaml.
struct CalibrationErrorSpec {
  double rotation_deg = 0.0;                                   ///< θ [deg]
  Eigen::Vector3d rotation_axis = Eigen::Vector3d::Zero();     ///< a (any length; zero: random from the seed)
  double translation_m = 0.0;                                  ///< t [m]
  Eigen::Vector3d translation_dir = Eigen::Vector3d::Zero();   ///< d (any length; zero: random from the seed)
  double time_offset_s = 0.0;                                  ///< δt [s]

  template <class V>
  void visitFields(V& v) {
    // Bounds: half a turn; 1 m and 0.5 s are far beyond any calibration an estimator starts from.
    v("rotation_deg", rotation_deg, "[deg] rotation error of the nominal R_bc",
      Constraint::range(0.0, 180.0));
    v("rotation_axis", rotation_axis, "[-] its axis in the body frame (zero: random from the seed)");
    v("translation_m", translation_m, "[m] position error of the nominal p_bc", Constraint::range(0.0, 1.0));
    v("translation_dir", translation_dir, "[-] its direction in the body frame (zero: random from the seed)");
    v("time_offset_s", time_offset_s, "[s] nominal minus true time_offset_s", Constraint::range(-0.5, 0.5));
  }
  bool any() const { return rotation_deg != 0.0 || translation_m != 0.0 || time_offset_s != 0.0; }
};

struct CameraSpec {
  std::string name;                 ///< folder name (default camN)
  int width = 752, height = 480;    ///< [px]
  double fx = 458.654, fy = 457.296, cx = 367.215, cy = 248.375;  ///< [px] (EuRoC cam0)
  std::string distortion_model = "radial-tangential";
  std::vector<double> distortion_coeffs = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  std::string orientation = "forward";   ///< forward | down | up | backward | identity (R_bc preset)
  Eigen::Vector3d rpy_bc = Eigen::Vector3d::Zero();  ///< extra rotation after the preset [rad]
  Eigen::Vector3d p_bc = Eigen::Vector3d::Zero();    ///< camera position in the body [m]
  double rate_hz = 20.0;            ///< [Hz]
  double phase_s = 0.0;             ///< first trigger time (IMU clock, from the start) [s]
  double time_offset_s = 0.0;       ///< t_imu = t_cam + offset [s]
  RenderOptions render;
  CalibrationErrorSpec calibration_error;  ///< nominal (sensor.yaml) vs true calibration

  template <class V>
  void visitFields(V& v) {
    v("name", name, "[-] folder name (default camN)");
    v("width", width, "[px] image width", Constraint::range(8, 8192));
    v("height", height, "[px] image height", Constraint::range(8, 8192));
    v("fx", fx, "[px] focal length x", Constraint::positive());
    v("fy", fy, "[px] focal length y", Constraint::positive());
    v("cx", cx, "[px] principal point x");
    v("cy", cy, "[px] principal point y");
    v("distortion_model", distortion_model, "[-] none | radial-tangential | radtan | equidistant");
    v("distortion_coeffs", distortion_coeffs, "[-] k1 k2 p1 p2 (radtan) or k1..k4 (equidistant)");
    v("orientation", orientation, "[-] R_bc preset",
      Constraint::oneOf({"forward", "down", "up", "backward", "identity"}));
    v("rpy_bc", rpy_bc, "[rad] rotation applied after the preset (ZYX roll, pitch, yaw)");
    v("p_bc", p_bc, "[m] camera position in the body frame");
    // <= 1 kHz: beyond any camera a VIO runs on; >= 0.1 Hz: two frames within a short scenario.
    v("rate_hz", rate_hz, "[Hz] frame rate", Constraint::range(0.1, 1000.0));
    v("phase_s", phase_s, "[s] first trigger time", Constraint::nonNegative());
    v("time_offset_s", time_offset_s, "[s] t_imu = t_cam + offset", Constraint::range(-1.0, 1.0));
    v.section("render", render, "image formation");
    v.section("calibration_error", calibration_error, "nominal (sensor.yaml) minus true calibration");
  }
  /// The true calibration (rendering, stamps, observations; camN/sensor_truth.yaml).
  Result<CameraCalibration> calibration(int index) const;
  /// The nominal calibration written to camN/sensor.yaml: calibration(index) with
  /// calibration_error applied (random axes drawn from `seed` and `index`); equal to it when the
  /// error is zero.
  Result<CameraCalibration> nominalCalibration(int index, uint64_t seed) const;
};

struct DepthSpec {
  int camera = 0;              ///< camera index the depth image is registered to
  double min_range = 0.1;      ///< [m]
  double max_range = 10.0;     ///< [m]
  double noise_coeff = 0.002;  ///< σ_z = noise_coeff · z² [1/m] (RealSense-like)
  double hole_fraction = 0.01; ///< random pixels without return [-]
  double edge_threshold = 0.1; ///< relative depth jump that leaves a hole (flying pixels) [-]
  double scale_m = 0.001;      ///< metres per PNG unit (1 mm)

  template <class V>
  void visitFields(V& v) {
    v("camera", camera, "[-] camera index the depth is registered to", Constraint::range(0, 64));
    v("min_range", min_range, "[m] minimum range", Constraint::nonNegative());
    v("max_range", max_range, "[m] maximum range", Constraint::positive());
    v("noise_coeff", noise_coeff, "[1/m] depth noise σ = c z²", Constraint::range(0.0, 1.0));
    v("hole_fraction", hole_fraction, "[-] random holes", Constraint::range(0, 1));
    v("edge_threshold", edge_threshold, "[-] relative jump to neighbours that drops a pixel", Constraint::positive());
    v("scale_m", scale_m, "[m] per 16-bit unit", Constraint::positive());
  }
};

struct RangeSpec {
  bool enabled = false;
  double rate_hz = 50.0;        ///< [Hz]
  double max_range = 8.0;       ///< [m]
  double noise_std = 0.01;      ///< [m]
  Eigen::Vector3d p_br = Eigen::Vector3d::Zero();  ///< sensor position in the body [m]; points along −z_b
  /// Drop-outs (sim/range_sim.h): bursts of no return (0) starting at this mean rate (Poisson),
  /// each dropout_duration_s long [Hz]; 0: none.
  double dropout_rate_hz = 0.0;
  double dropout_duration_s = 0.2;  ///< [s]
  /// Spurious short returns (dust, a leg, a passing object): this fraction of the readings is
  /// replaced by a range uniform in [outlier_min_m, true range) [-]; 0: none.
  double outlier_fraction = 0.0;
  double outlier_min_m = 0.05;  ///< [m]

  template <class V>
  void visitFields(V& v) {
    v("enabled", enabled, "[bool] write mav0/range0");
    v("rate_hz", rate_hz, "[Hz] sample rate", Constraint::range(0.1, 1000.0));
    v("max_range", max_range, "[m] maximum range (beyond: 0 = no return)", Constraint::range(0.01, 1000.0));
    v("noise_std", noise_std, "[m] noise standard deviation", Constraint::range(1e-9, 10.0));
    v("p_br", p_br, "[m] sensor position in the body frame");
    v("dropout_rate_hz", dropout_rate_hz, "[Hz] mean rate of no-return bursts (0: none)", Constraint::range(0.0, 100.0));
    v("dropout_duration_s", dropout_duration_s, "[s] length of each no-return burst", Constraint::range(0.0, 60.0));
    v("outlier_fraction", outlier_fraction, "[-] readings replaced by a spurious shorter return",
      Constraint::range(0.0, 1.0));
    v("outlier_min_m", outlier_min_m, "[m] shortest spurious return", Constraint::range(0.0, 1000.0));
  }
};

struct LandmarkSpec {
  bool enabled = true;
  int count = 2000;          ///< points sampled uniformly by area on the scene's surfaces
  double max_range = 20.0;   ///< observations farther than this are not written [m]

  template <class V>
  void visitFields(V& v) {
    v("enabled", enabled, "[bool] write landmarks.csv and observations.csv");
    v("count", count, "[-] number of landmarks", Constraint::range(0, 1000000));
    v("max_range", max_range, "[m] skip observations farther than this", Constraint::positive());
  }
};

struct ScenarioOptions {
  std::string name = "scenario";
  double duration_s = 10.0;     ///< [s]
  int seed = 1;
  long long time_origin_ns = 1'000'000'000;  ///< stamp of trajectory time 0 [ns]
  /// zlib level of the PNGs. 0 (stored) is the default: with the explicit level EurocWriter
  /// passes, libpng tries all five row filters, and level 1 then costs ~2.3x the encoding time
  /// of level 0 for files ~40 % smaller (docs/sim.md, "Speed").
  int png_compression = 0;
  SceneSpec scene;
  TrajectorySpec trajectory;
  ImuSimOptions imu;
  RangeSpec rangefinder;
  LandmarkSpec landmarks;

  template <class V>
  void visitFields(V& v) {
    v("name", name, "[-] scenario name");
    // One day at most: the IMU stream is held in memory (at 10 kHz: 8.6e8 samples; see validate).
    v("duration_s", duration_s, "[s] dataset length", Constraint::range(1e-3, 86400.0));
    v("seed", seed, "[-] random seed (noise, textures, clutter)", Constraint::nonNegative());
    v("time_origin_ns", time_origin_ns, "[ns] stamp of t = 0", Constraint::range(1e9, 4e18));
    v("png_compression", png_compression, "[-] PNG zlib level (0 = fastest, larger files)", Constraint::range(0, 9));
    v.section("scene", scene, "environment");
    v.section("trajectory", trajectory, "body trajectory");
    v.section("imu", imu, "IMU model");
    v.section("rangefinder", rangefinder, "downward rangefinder");
    v.section("landmarks", landmarks, "ground-truth landmarks");
  }
  /// Cross-field limits: at most kMaxImuSamples IMU samples (rate_hz x duration_s), so that a
  /// typo cannot ask for tens of GB of samples.
  Status validate() const;
  static constexpr double kMaxImuSamples = 1e8;
};

/// A parsed scenario.
struct Scenario {
  ScenarioOptions opts;
  std::vector<CameraSpec> cameras;
  std::vector<DepthSpec> depth;
  std::string source;  ///< file it came from
};

/// Parses a scenario file (see file comment). Relative paths inside (texture, mask, trajectory
/// and recorded IMU files) are taken from the working directory if they exist there, else
/// resolved against the scenario file's folder.
Result<Scenario> loadScenario(const std::string& path);

/// Builds the trajectory the scenario describes (duration from opts.duration_s).
Result<std::unique_ptr<SimTrajectory>> buildTrajectory(const TrajectorySpec& spec, double duration_s);

}  // namespace msvio::sim
