#pragma once
/// @file The sensor rig: every sensor's calibration, as one value passed to the estimator
/// instead of lists of calibrations (STYLE 11). Loaded by io/rig_io.h from an EuRoC/ASL folder's
/// sensor.yaml files or from Kalibr's camchain and IMU YAML; this header has no YAML in it.
///
/// Frames (docs/conventions.md): b is the body frame in which the dataset gives its extrinsics
/// (EuRoC T_BS) and its ground truth; i is the IMU; c_k camera k. Clocks: the IMU clock is the
/// reference; camera k's stamps are shifted by its time offset, t_imu = t_cam + time_offset_ns
/// (Kalibr's timeshift_cam_imu sign).

#include <optional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "msvio/core/pose.h"
#include "msvio/core/status.h"
#include "msvio/core/time.h"
#include "msvio/sensors/calibration.h"

namespace msvio {

struct Rig {
  std::vector<CameraCalibration> cameras;   ///< camera k: model, rate, T_bc, time offset
  /// Per camera (may be shorter than `cameras`; an empty Mat: none): CV_8UC1 of the camera's
  /// size, non-zero where features may be detected and tracked, zero over rig parts in view
  /// (3.1.4). Each camera's front-end takes its own (io/rig_io.h attachCameraMasks).
  std::vector<cv::Mat> masks;
  ImuCalibration imu;                       ///< T_bi, noise densities, rate
  /// The file the IMU calibration came from (e.g. ".../imu0/sensor.yaml"); empty: none was read
  /// and imu holds msvio's defaults (kDefaultImuNoise).
  std::string imu_source;
  std::vector<DepthCalibration> depth;      ///< depth cameras, each registered to a camera
  std::optional<RangeCalibration> rangefinder;

  /// A rig of these cameras with the IMU at the body origin and the default IMU noise.
  static Rig fromCameras(std::vector<CameraCalibration> cameras);

  /// Camera k's pose in the IMU frame, T_ic = T_bi⁻¹ · T_bc (what the estimator works with).
  Pose T_ic(int k) const { return imu.T_bi.inverse() * cameras.at(static_cast<size_t>(k)).T_bc; }
  /// A stamp of camera k in the IMU clock: t_imu = t_cam + time_offset_ns.
  Timestamp imuTime(int k, Timestamp t_cam_ns) const {
    return t_cam_ns + cameras.at(static_cast<size_t>(k)).time_offset_ns;
  }
  /// True when the IMU frame is the body frame exactly (T_bi = identity).
  bool imuIsBody() const;

  /// Checks: at least one camera; positive image size, focal lengths and rates; 4 distortion
  /// coefficients for a distorting model; finite extrinsics; positive IMU noise; |offset| < 1 s;
  /// depth cameras registered to an existing camera. The message names the sensor and field.
  Status validate() const;
};

}  // namespace msvio
