#pragma once
/// @file EuRoC / ASL dataset folders (also TUM-VI): `mav0/` with any number of cameras camN/
/// (data.csv "#timestamp [ns],filename", data/*.png, sensor.yaml), imu0/ (data.csv
/// "#timestamp [ns],w_x,w_y,w_z,a_x,a_y,a_z", sensor.yaml), optional depthN/ (16-bit PNG in
/// units of depth_scale, default mm, or 32-bit float TIFF in metres; data.csv like a camera;
/// optional sensor.yaml), optional range0/ (data.csv "#timestamp [ns],range [m]"), and ground
/// truth folders (state_groundtruth_estimate0/, vicon0/, leica0/, mocap0/) whose paths are
/// exposed for io/trajectory_io.h. docs/formats.md has the full description and the table of
/// warnings and outcomes.

#include <string>

#include "msvio/core/status.h"
#include "msvio/io/dataset.h"

namespace msvio {

/// Opens `path` (a mav0 folder or the folder holding mav0/) and indexes every stream.
/// Errors (Status): options invalid, folder missing, no camera and no IMU, a stream folder
/// without data.csv, a camera or IMU without sensor.yaml, a malformed sensor.yaml, an
/// unreadable file. Bad rows are warnings (DatasetReader::warnings()). Warnings are logged
/// through the spdlog logger `logger_name`.
Result<DatasetReader> openEuroc(const std::string& path, const DatasetOptions& options = {},
                                const std::string& logger_name = "io");

/// True if `path` looks like an EuRoC/ASL folder (has mav0/, or camN/ or imu0/ with data.csv).
bool isEurocFolder(const std::string& path);

}  // namespace msvio
