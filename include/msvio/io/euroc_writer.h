#pragma once
/// @file Writes EuRoC/ASL dataset folders (the layout io/euroc_reader.h reads):
///
///   ROOT/mav0/camN/{data.csv, data/<t_ns>.png, sensor.yaml}     8-bit grey PNG
///   ROOT/mav0/depthN/{data.csv, data/<t_ns>.png, sensor.yaml}   16-bit PNG, depth_scale units, 0 = none
///   ROOT/mav0/imu0/{data.csv, sensor.yaml}
///   ROOT/mav0/range0/{data.csv, sensor.yaml}                     "#timestamp [ns],range [m]"
///   ROOT/mav0/state_groundtruth_estimate0/data.csv               EuRoC state: p, q(wxyz), v, b_w, b_a
///
/// Camera and depth stamps are written as given (the camera clock: t_imu = t_cam +
/// CameraCalibration::time_offset_ns). Numbers are written with fmt's shortest round-trip
/// representation and PNGs with a fixed compression level, so the same input gives
/// byte-identical files.

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "msvio/core/measurements.h"
#include "msvio/core/pose.h"
#include "msvio/core/status.h"
#include "msvio/sensors/calibration.h"

namespace msvio {

/// One row of state_groundtruth_estimate0/data.csv.
struct GroundTruthState {
  Timestamp t_ns = 0;
  Pose T_wb;                                           ///< body pose in the world
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();       ///< [m/s]
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero(); ///< [rad/s]
  Eigen::Vector3d acc_bias = Eigen::Vector3d::Zero();  ///< [m/s^2]
};

class EurocWriter {
 public:
  /// Creates ROOT/mav0 (and ROOT). `png_compression` is zlib's level 0-9.
  static Result<EurocWriter> create(const std::string& root, int png_compression = 1);
  EurocWriter(EurocWriter&&) noexcept;
  EurocWriter& operator=(EurocWriter&&) noexcept;
  ~EurocWriter();

  /// Adds camera folder mav0/<calib.name>/ with its sensor.yaml; returns its index for writeImage.
  Result<int> addCamera(const CameraCalibration& calib);
  /// Writes an 8-bit image stamped t_cam_ns (camera clock) and its data.csv row.
  Status writeImage(int cam, Timestamp t_cam_ns, const cv::Mat& image);
  /// Adds depth folder mav0/<calib.name>/ (sensor.yaml with depth_scale, ranges, camera_index).
  Result<int> addDepth(const DepthCalibration& calib);
  /// Writes a CV_16UC1 depth image (units of depth_scale, 0 = no return).
  Status writeDepth(int depth, Timestamp t_ns, const cv::Mat& depth16);
  /// Creates mav0/imu0/ with its sensor.yaml.
  Status setImu(const ImuCalibration& calib);
  Status writeImu(const ImuSample& s);
  /// Creates mav0/range0/ with its sensor.yaml (T_BS, max_range, noise_std).
  Status setRange(const RangeCalibration& calib);
  Status writeRange(const RangeSample& s);
  /// Appends one ground-truth row (creates the folder on first use).
  Status writeGroundTruth(const GroundTruthState& s);
  /// Flushes and closes every file; reports the first write error.
  Status close();

  const std::string& mav0() const { return mav0_; }

 private:
  EurocWriter() = default;
  struct File;
  Status openCsv(const std::string& path, const std::string& header, std::unique_ptr<File>* f);
  Status writePng(const std::string& path, const cv::Mat& img);

  std::string mav0_;
  int png_compression_ = 1;
  std::vector<std::string> cam_dirs_, depth_dirs_;
  std::vector<std::unique_ptr<File>> cam_csv_, depth_csv_;
  std::unique_ptr<File> imu_csv_, range_csv_, gt_csv_;
};

}  // namespace msvio
