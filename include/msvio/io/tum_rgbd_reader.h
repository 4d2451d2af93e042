#pragma once
/// @file TUM RGB-D benchmark folders (rgbd_dataset_freiburg*): rgb.txt and depth.txt
/// ("timestamp filename" per line, seconds as decimals, '#' comments), accelerometer.txt
/// ("timestamp ax ay az" [s, m/s^2]) and groundtruth.txt ("timestamp tx ty tz qx qy qz qw").
///
/// The colour images become camera 0 (decoded to grey unless dataset.grayscale is false) and the
/// depth images depth stream 0 registered to it, scaled by dataset.tum_depth_scale (TUM: 1/5000 m
/// per unit). The intrinsics are dataset.tum_intrinsics (TUM's ROS default 525/525/319.5/239.5,
/// no distortion) unless the folder has an ETH3D-style calibration.txt ("fx fy cx cy"). The
/// accelerometer has no gyro, so it is not merged into the stream: see
/// DatasetReader::accelerometerSamples(). groundtruth.txt is listed in groundTruth() (format "tum").

#include <string>

#include "msvio/core/status.h"
#include "msvio/io/dataset.h"

namespace msvio {

/// Opens a TUM RGB-D folder. Errors: options invalid, folder or rgb.txt missing, unreadable
/// file, malformed calibration.txt. Bad rows are warnings, as for EuRoC.
Result<DatasetReader> openTumRgbd(const std::string& path, const DatasetOptions& options = {},
                                  const std::string& logger_name = "io");

/// True if `path` is a folder with an rgb.txt.
bool isTumRgbdFolder(const std::string& path);

/// Opens `path` as EuRoC/ASL (mav0/ or camN/, imu0/) or TUM RGB-D (rgb.txt), whichever it is.
Result<DatasetReader> openDataset(const std::string& path, const DatasetOptions& options = {},
                                  const std::string& logger_name = "io");

}  // namespace msvio
