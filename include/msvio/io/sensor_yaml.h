#pragma once
/// @file EuRoC/ASL `sensor.yaml` files: reading them into the calibration records of
/// sensors/calibration.h and writing them back (docs/formats.md lists every key).
///
/// Camera keys: sensor_type (camera), T_BS {rows: 4, cols: 4, data: [16, row-major]}, rate_hz,
/// resolution [w, h], camera_model (pinhole), intrinsics [fu, fv, cu, cv], distortion_model
/// (radial-tangential | radtan | equidistant | none), distortion_coefficients; msvio also reads
/// and writes time_offset_ns (t_imu = t_cam + offset; Kalibr's timeshift_cam_imu [s] is read too).
/// IMU keys: sensor_type (imu), T_BS, rate_hz, gyroscope_noise_density, gyroscope_random_walk,
/// accelerometer_noise_density, accelerometer_random_walk.
/// Unknown keys (comment, ...) are ignored: these files come from other tools. A key of the wrong
/// type, a missing required key or an inconsistent value is an error "file:line: key 'k': ...".

#include <Eigen/Core>
#include <string>

#include "msvio/core/status.h"
#include "msvio/sensors/calibration.h"

namespace msvio {

/// Reads a camera sensor.yaml. `name` is stored in the calibration (empty: the name of the
/// folder holding the file, e.g. "cam0").
Result<CameraCalibration> readCameraSensorYaml(const std::string& path, const std::string& name = "");

/// Reads an IMU sensor.yaml (noise densities, random walks, rate, T_BS).
Result<ImuCalibration> readImuSensorYaml(const std::string& path, const std::string& name = "");

/// Reads an optional depth-camera sensor.yaml (msvio keys: depth_scale [m/unit], min_range [m],
/// max_range [m], camera_index). Keys that are absent keep the values of `defaults`.
Result<DepthCalibration> readDepthSensorYaml(const std::string& path, const DepthCalibration& defaults);

/// Reads an optional rangefinder sensor.yaml (T_BS, max_range [m], noise_std [m]).
Result<RangeCalibration> readRangeSensorYaml(const std::string& path, const RangeCalibration& defaults);

/// Writes a camera sensor.yaml in the EuRoC layout (values at full double precision, so
/// readCameraSensorYaml gives them back exactly). Creates no directories.
Status writeCameraSensorYaml(const std::string& path, const CameraCalibration& calib);

/// Writes an IMU sensor.yaml in the EuRoC layout.
Status writeImuSensorYaml(const std::string& path, const ImuCalibration& calib);

/// The text writeCameraSensorYaml / writeImuSensorYaml put in the file.
std::string cameraSensorYamlString(const CameraCalibration& calib);
std::string imuSensorYamlString(const ImuCalibration& calib);

/// EuRoC name of a distortion model ("radial-tangential", "equidistant", "none").
const char* distortionModelName(DistortionModel model);

/// Parses a distortion model name; accepts "radial-tangential", "radtan", "equidistant",
/// "fisheye", "none", "pinhole" (case-sensitive). False for anything else.
bool parseDistortionModel(const std::string& name, DistortionModel& model);

/// Converts a 4x4 homogeneous transform to a Pose. Fails when the last row is not [0 0 0 1]
/// or the rotation block is not orthonormal with det +1 within `tol`.
Result<Pose> poseFromMatrix4(const Eigen::Matrix4d& T, double tol = 1e-5);

}  // namespace msvio
