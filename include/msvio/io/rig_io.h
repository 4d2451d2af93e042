#pragma once
/// @file Loading a sensor Rig (sensors/rig.h) from a dataset's sensor.yaml files or from Kalibr's
/// calibration output (docs/formats.md, "Kalibr calibration").
///
/// Kalibr camchain (kalibr_calibrate_imu_camera's camchain-imucam.yaml), one map per camera
/// cam0, cam1, ...: camera_model (pinhole), intrinsics [fu, fv, pu, pv], distortion_model
/// (radtan | equidistant | none), distortion_coeffs, resolution [w, h], T_cam_imu (4 rows of 4:
/// x_c = T_cam_imu x_i), timeshift_cam_imu [s] (t_imu = t_cam + shift); rostopic, cam_overlaps
/// and T_cn_cnm1 are ignored (T_cn_cnm1 follows from the T_cam_imu). Kalibr has no frame rate:
/// an optional msvio key rate_hz, else 20 Hz (informational; the estimator uses the stamps).
/// Kalibr IMU YAML (imu.yaml): accelerometer_noise_density, accelerometer_random_walk,
/// gyroscope_noise_density, gyroscope_random_walk, update_rate [Hz], at the top level or inside
/// a map imu0 (Kalibr's multi-IMU output), which may also give T_i_b (x_i = T_i_b x_b; default
/// identity: Kalibr's body frame is its IMU).

#include <string>

#include "msvio/core/status.h"
#include "msvio/io/dataset.h"
#include "msvio/sensors/rig.h"

namespace msvio {

/// The rig of an opened dataset: its cameras (those the reader kept, dataset.cameras), the
/// imu0/sensor.yaml calibration (absent: the default IMU noise, imu_source empty), depth cameras
/// registered to a kept camera, the rangefinder.
Rig rigFromDataset(const DatasetReader& reader);

/// Loads the feature masks (DatasetOptions::masks: one PNG path per camera of the rig, "" for
/// none) into rig.masks: 8-bit grey of the camera's size, binarized (non-zero = allowed). Errors
/// name the file and the camera: missing or undecodable file, wrong size, more masks than cameras,
/// a mask that allows nothing.
Status attachCameraMasks(Rig& rig, const std::vector<std::string>& files);

/// Reads a Kalibr camchain and, when `imu_path` is not empty, a Kalibr IMU YAML (otherwise
/// the IMU has the default noise and is the body frame). Errors name file, line and key.
Result<Rig> readKalibrRig(const std::string& camchain_path, const std::string& imu_path = "");

}  // namespace msvio
