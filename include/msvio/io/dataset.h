#pragma once
/// @file One timestamp-ordered stream of measurements from a recorded dataset (EuRoC/ASL,
/// TUM-VI, TUM RGB-D; see euroc_reader.h, tum_rgbd_reader.h and docs/formats.md).
///
/// Opening a dataset reads every data.csv into a compact index (time stamps, file names, IMU
/// and range values); images are decoded only when the consumer asks, so an hour-long
/// recording costs a few tens of MB, not its image size. Bad rows never stop the reader: each
/// is skipped or dropped with a DatasetWarning that names file and line, logged through the
/// reader's spdlog logger and kept in warnings() for the caller (tests, CLI summaries).
///
/// Merge order: by time stamp on the IMU clock (a camera's or its depth stream's stamps plus the
/// camera's time_offset_ns; the stamps handed out stay the sensor's own); at equal stamps IMU
/// first (so the IMU covers the image time), then range, cameras, depth, each in stream order.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "msvio/core/measurements.h"
#include "msvio/core/params.h"
#include "msvio/core/status.h"
#include "msvio/sensors/calibration.h"
#include "msvio/sensors/image_frame.h"

namespace msvio {

/// Options of the dataset readers (config section `dataset`).
struct DatasetOptions {
  std::vector<std::string> cameras;  ///< camera folders to use (e.g. ["cam0"]); empty: all
  /// Feature masks, one PNG per camera used (in the order of the cameras read), "" for none: grey
  /// images of the camera's size, non-zero where features may be (3.1.4). Paths as given.
  std::vector<std::string> masks;
  bool use_imu = true;
  bool use_depth = true;
  bool use_range = true;
  bool require_imu = true;
  bool check_image_files = true;
  bool grayscale = true;
  double depth_scale = 0.001;           ///< [m/unit] 16-bit depth PNGs (EuRoC-style depthN/)
  double tum_depth_scale = 1.0 / 5000;  ///< [m/unit] TUM RGB-D depth PNGs
  Eigen::Vector4d tum_intrinsics{525.0, 525.0, 319.5, 239.5};  ///< [px] fx fy cx cy
  double imu_gap_factor = 3.0;   ///< [-] gap warning above this many sample periods
  int max_logged_warnings = 20;  ///< [-] per warning kind; all are kept in warnings()

  template <class V>
  void visitFields(V& v) {
    v("cameras", cameras, "camera folders to read, e.g. [cam0]; empty reads every camN/");
    v("masks", masks,
      "feature mask PNG per camera read (same order; \"\" = none): non-zero where features may be, zero over rig "
      "parts in view");
    v("use_imu", use_imu, "merge imu0/ into the stream");
    v("use_depth", use_depth, "merge depthN/ (EuRoC) or depth.txt (TUM RGB-D) into the stream");
    v("use_range", use_range, "merge range0/ into the stream");
    v("require_imu", require_imu, "an EuRoC folder without imu0/ is an error");
    v("check_image_files", check_image_files,
      "check at open that every data.csv row's image exists (missing: warn and skip the row)");
    v("grayscale", grayscale, "decode camera images as 8-bit grey (else as stored)");
    v("depth_scale", depth_scale, "[m/unit] scale of 16-bit depth PNGs when depthN/sensor.yaml has none",
      Constraint::positive());
    v("tum_depth_scale", tum_depth_scale, "[m/unit] scale of TUM RGB-D depth PNGs (TUM: 1/5000)",
      Constraint::positive());
    v("tum_intrinsics", tum_intrinsics, "[px] fx fy cx cy of the TUM RGB-D colour camera (TUM's ROS default)",
      Constraint::positive());
    v("imu_gap_factor", imu_gap_factor, "[-] warn when two IMU samples are more than this many periods apart",
      Constraint::range(1.0, 1e9));
    v("max_logged_warnings", max_logged_warnings, "[-] log at most this many warnings of each kind",
      Constraint::nonNegative());
  }
};

/// What went wrong with one row, file or image; the outcome is in docs/formats.md.
enum class WarningKind {
  kMalformedRow,  ///< wrong column count or a field that is not a number: row skipped
  kNonFinite,     ///< NaN or inf value: row skipped
  kOutOfOrder,    ///< time stamp earlier than the previous row's: row dropped
  kDuplicate,     ///< time stamp equal to the previous row's: row dropped
  kMissingImage,  ///< data.csv row whose image file does not exist: row skipped
  kBadImage,      ///< image that cannot be decoded, or of the wrong size/type: frame skipped
  kImuGap,        ///< IMU samples further apart than imu_gap_factor periods (kept)
};

/// Short name of a warning kind ("malformed-row", ...).
const char* warningKindName(WarningKind kind);

struct DatasetWarning {
  WarningKind kind = WarningKind::kMalformedRow;
  std::string file;     ///< the file the problem is in
  int line = 0;         ///< 1-based line in `file`; 0 when not about one line
  Timestamp t_ns = 0;   ///< time stamp concerned, when known
  std::string message;  ///< "file:line: what happened and the outcome"
};

/// A camera frame in the stream; its pixels are read by DatasetReader::loadImage.
struct CameraFrameRef {
  Timestamp t_ns = 0;  ///< [ns]
  int cam_id = 0;      ///< index into DatasetReader::cameras()
  uint32_t row = 0;    ///< index of the frame within its stream
};

/// A depth frame in the stream; its pixels are read by DatasetReader::loadDepth.
struct DepthFrameRef {
  Timestamp t_ns = 0;  ///< [ns]
  int depth_id = 0;    ///< index into DatasetReader::depthCameras()
  uint32_t row = 0;
};

/// One element of the merged stream (images by reference, loaded lazily).
using Measurement = std::variant<ImuSample, CameraFrameRef, DepthFrameRef, RangeSample>;
/// One element of the merged stream with images decoded.
using LoadedMeasurement = std::variant<ImuSample, ImageFrame, DepthFrame, RangeSample>;

/// A ground-truth file found in the dataset (parsed by io/trajectory_io.h).
struct GroundTruthSource {
  std::string name;    ///< folder or file name, e.g. "state_groundtruth_estimate0"
  std::string path;    ///< the data file
  std::string format;  ///< "euroc-csv" or "tum"
};

/// Per-stream summary, e.g. for `msvio` commands that describe a dataset.
struct StreamSummary {
  std::string name;      ///< "imu0", "cam1", "depth0", "range0", "rgb", ...
  std::string file;      ///< its index file (data.csv, rgb.txt, ...)
  size_t rows_read = 0;  ///< data rows in the file (comments and blank lines excluded)
  size_t count = 0;      ///< rows kept in the stream
  Timestamp first_ns = 0, last_ns = 0;
};

class DatasetReader {
 public:
  struct Impl;  ///< filled by the format-specific open functions
  explicit DatasetReader(std::unique_ptr<Impl> impl);
  DatasetReader(DatasetReader&&) noexcept;
  DatasetReader& operator=(DatasetReader&&) noexcept;
  ~DatasetReader();

  /// Next measurement in time order; false once the stream is exhausted.
  bool next(Measurement& out);
  /// Like next(), but decodes images; frames that fail to load are skipped (with a warning).
  bool nextLoaded(LoadedMeasurement& out);
  /// Back to the first measurement.
  void rewind();
  /// Total number of measurements in the merged stream.
  size_t size() const;

  /// Decodes a camera frame. On failure (unreadable, truncated, wrong size) records a
  /// kBadImage warning and returns the error.
  Result<ImageFrame> loadImage(const CameraFrameRef& ref);
  /// Decodes a depth frame to metres (CV_32FC1, 0 = no measurement); failures as loadImage.
  Result<DepthFrame> loadDepth(const DepthFrameRef& ref);
  std::string imagePath(const CameraFrameRef& ref) const;
  std::string depthPath(const DepthFrameRef& ref) const;

  /// "euroc" or "tum-rgbd".
  const std::string& format() const;
  /// The folder read (the mav0 folder for EuRoC).
  const std::string& root() const;
  const std::vector<CameraCalibration>& cameras() const;
  const std::optional<ImuCalibration>& imu() const;
  const std::vector<DepthCalibration>& depthCameras() const;
  const std::optional<RangeCalibration>& rangefinder() const;
  const std::vector<GroundTruthSource>& groundTruth() const;
  /// The whole IMU / range stream (already in memory: small next to images).
  const std::vector<ImuSample>& imuSamples() const;
  const std::vector<RangeSample>& rangeSamples() const;
  /// Accelerometer-only samples (TUM RGB-D accelerometer.txt) [s stamps in ns, m/s^2]; not merged.
  const std::vector<std::pair<Timestamp, Eigen::Vector3d>>& accelerometerSamples() const;
  /// Stamps of camera `cam_id`'s frames / depth stream `depth_id`'s frames.
  const std::vector<Timestamp>& imageTimes(int cam_id) const;
  const std::vector<Timestamp>& depthTimes(int depth_id) const;
  std::vector<StreamSummary> streams() const;

  const std::vector<DatasetWarning>& warnings() const;
  size_t warningCount(WarningKind kind) const;
  /// One line per warning kind with its count, e.g. "missing-image: 4 (cam1/data.csv)".
  std::string warningSummary() const;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace msvio
