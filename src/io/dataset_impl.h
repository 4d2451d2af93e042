#pragma once
/// @file Private state of DatasetReader, shared by the format-specific open functions
/// (euroc_reader.cpp, tum_rgbd_reader.cpp) and the merge / lazy loading in dataset.cpp.

#include <spdlog/logger.h>

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "image_file.h"
#include "msvio/io/dataset.h"

namespace msvio {

namespace io_detail {

/// Index of one image stream: stamps, file names packed into one string, csv line numbers.
/// 16 bytes plus the file name per frame; no per-frame allocation.
struct ImageIndex {
  std::string name;      ///< "cam0", "depth0", "rgb"
  std::string csv_path;  ///< data.csv / rgb.txt
  std::string dir;       ///< folder the file names are relative to, with a trailing '/'
  std::vector<Timestamp> t_ns;
  std::vector<uint32_t> name_end;  ///< end offset of frame i's name in `names`
  std::vector<uint32_t> line;      ///< its line in csv_path
  std::string names;
  size_t rows_read = 0;
  int expect_width = 0, expect_height = 0;  ///< 0: size not checked at load
  double depth_scale = 1.0;                 ///< [m/unit] 16-bit depth only

  std::string_view fileName(size_t i) const {
    const uint32_t begin = i == 0 ? 0 : name_end[i - 1];
    return std::string_view(names).substr(begin, name_end[i] - begin);
  }
  std::string path(size_t i) const { return dir + std::string(fileName(i)); }
};

enum class TimeFormat { kNanoseconds, kSeconds };

}  // namespace io_detail

struct DatasetReader::Impl {
  std::string format;
  std::string root;
  DatasetOptions options;
  std::shared_ptr<spdlog::logger> logger;
  std::vector<DatasetWarning> warnings;
  std::array<int, 8> logged{};

  std::vector<CameraCalibration> cameras;
  std::vector<io_detail::ImageIndex> cam_streams;
  std::vector<DepthCalibration> depth_cams;
  std::vector<io_detail::ImageIndex> depth_streams;
  std::optional<ImuCalibration> imu;
  std::vector<ImuSample> imu_samples;
  std::string imu_csv;
  size_t imu_rows_read = 0;
  std::optional<RangeCalibration> range;
  std::vector<RangeSample> range_samples;
  std::string range_csv;
  size_t range_rows_read = 0;
  std::vector<std::pair<Timestamp, Eigen::Vector3d>> accel_samples;
  std::vector<GroundTruthSource> ground_truth;
  io_detail::ImageLoader images;  ///< loadImage / loadDepth decoding (reused buffers)

  // Merge cursors.
  size_t imu_pos = 0, range_pos = 0;
  std::vector<size_t> cam_pos, depth_pos;

  /// Records a warning "file:line: what" (line 0: "file: what"), logging the first
  /// options.max_logged_warnings of each kind.
  void warn(WarningKind kind, const std::string& file, int line, Timestamp t_ns, const std::string& what);

  /// Reads a table whose first field is a time stamp and whose other `num_values` fields are
  /// numbers; calls on_row(t_ns, values, line) for every well-formed, finite, strictly
  /// increasing row and warns about the others. Errors: the file cannot be opened or read.
  using RowCallback = std::function<void(Timestamp t_ns, const double* values, int line)>;
  Status readNumericTable(const std::string& path, char delim, io_detail::TimeFormat time, size_t num_values,
                          size_t& rows_read, const RowCallback& on_row);

  /// Reads an image index: rows "time, file name" (EuRoC data.csv or TUM rgb.txt). Rows whose
  /// file is missing are skipped with a warning when options.check_image_files.
  Status readImageIndex(io_detail::ImageIndex& index, char delim, io_detail::TimeFormat time);

  /// Warns about gaps in imu_samples longer than options.imu_gap_factor periods.
  void checkImuGaps(double rate_hz);

  /// Resets the merge cursors to the stream starts.
  void resetCursors();
};

}  // namespace msvio
