#pragma once
/// @file Plain calibration records as they appear in EuRoC/ASL sensor.yaml files. The io/
/// module reads and writes them; camera models (camera.h) are built from CameraCalibration.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "msvio/core/pose.h"
#include "msvio/core/time.h"

namespace msvio {

/// Lens distortion models supported by the camera models.
enum class DistortionModel {
  kNone,                ///< pure pinhole
  kRadialTangential,    ///< k1, k2, p1, p2 (OpenCV / EuRoC "radial-tangential")
  kEquidistant,         ///< k1..k4 (Kannala-Brandt / OpenCV fisheye, EuRoC "equidistant")
};

/// One camera: intrinsics, distortion, extrinsics and timing.
struct CameraCalibration {
  std::string name = "cam0";
  int width = 752;                    ///< [px]
  int height = 480;                   ///< [px]
  double fx = 458.654, fy = 457.296;  ///< focal lengths [px]
  double cx = 367.215, cy = 248.375;  ///< principal point [px]
  DistortionModel distortion = DistortionModel::kNone;
  std::vector<double> distortion_coeffs;  ///< model-dependent, see DistortionModel
  Pose T_bc;                              ///< camera pose in the body frame: x_b = T_bc x_c
  double rate_hz = 20.0;                  ///< nominal frame rate [Hz]
  Timestamp time_offset_ns = 0;           ///< t_imu = t_cam + time_offset_ns
};

/// A camera's calibration as the window estimates it (App. E): the extrinsic in the window's
/// body frame (the IMU) and the camera–IMU time offset, t_imu = t_cam + d.
struct CameraCalibrationEstimate {
  Pose T_ic;
  double time_offset_s = 0.0;
  /// σ of the estimate from the last optimization's covariance (marginal over the window): the
  /// extrinsic's tangent [δp (m, in the IMU frame: p_ic + δp), δθ (rad, about the camera's axes:
  /// q_ic ⊗ Exp(δθ); docs/backend.md "Manifold convention")], then the time offset (s); 0 where
  /// that part is not estimated.
  Eigen::Matrix<double, 7, 1> sigma = Eigen::Matrix<double, 7, 1>::Zero();
};

/// msvio's default IMU noise, continuous-time densities: EuRoC's ADIS16448
/// (../shared/data/euroc_v101_static/mav0/imu0/sensor.yaml). The one place these numbers are
/// written: ImuCalibration, ImuOptions (imu/) and ImuSimOptions (sim/) take their defaults here.
struct DefaultImuNoise {
  static constexpr double kGyroNoiseDensity = 1.6968e-04;  ///< [rad/s/sqrt(Hz)]
  static constexpr double kGyroRandomWalk = 1.9393e-05;    ///< [rad/s^2/sqrt(Hz)]
  static constexpr double kAccNoiseDensity = 2.0000e-3;    ///< [m/s^2/sqrt(Hz)]
  static constexpr double kAccRandomWalk = 3.0000e-3;      ///< [m/s^3/sqrt(Hz)]
};

/// IMU noise model (continuous-time densities as in EuRoC sensor.yaml).
struct ImuCalibration {
  std::string name = "imu0";
  double gyro_noise_density = DefaultImuNoise::kGyroNoiseDensity;  ///< [rad/s/sqrt(Hz)]
  double gyro_random_walk = DefaultImuNoise::kGyroRandomWalk;      ///< [rad/s^2/sqrt(Hz)]
  double acc_noise_density = DefaultImuNoise::kAccNoiseDensity;    ///< [m/s^2/sqrt(Hz)]
  double acc_random_walk = DefaultImuNoise::kAccRandomWalk;        ///< [m/s^3/sqrt(Hz)]
  double rate_hz = 200.0;                     ///< [Hz]
  Pose T_bi;                                  ///< IMU pose in the body frame: x_b = T_bi x_i
};

/// Depth camera aligned with a colour/grey camera.
struct DepthCalibration {
  std::string name = "depth0";
  int camera_index = 0;         ///< index of the camera it is registered to
  double scale_m = 0.001;       ///< metres per unit for 16-bit images (1 mm)
  double min_range_m = 0.1;     ///< [m]
  double max_range_m = 10.0;    ///< [m]
};

/// Downward rangefinder.
struct RangeCalibration {
  std::string name = "range0";
  Pose T_br;                    ///< sensor pose in the body frame; measures along +z of the sensor
  double max_range_m = 8.0;     ///< [m]
  double noise_std_m = 0.01;    ///< [m]
};

}  // namespace msvio
