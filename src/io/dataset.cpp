#include <fmt/format.h>
#include <fmt/ranges.h>
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgcodecs.hpp>

#include "csv_util.h"
#include "dataset_impl.h"

namespace msvio {

using io_detail::ImageIndex;
using io_detail::LineReader;
using io_detail::NumberParse;
using io_detail::TimeFormat;

namespace {

constexpr size_t kMaxFields = 16;

bool fileExists(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

/// Parses a row's time stamp; "" on success, else why the row is skipped.
std::string parseTime(std::string_view field, TimeFormat format, Timestamp& t) {
  if (field.empty()) return "the time stamp is empty";
  if (format == TimeFormat::kSeconds) {
    if (io_detail::parseSecondsToNs(field, t)) return "";
    return fmt::format("time stamp '{}' is not a number of seconds below 9223372035", field);
  }
  if (!io_detail::parseInt64(field, t)) {
    return fmt::format("time stamp '{}' is not an integer number of nanoseconds (int64)", field);
  }
  if (t < 0) return fmt::format("time stamp {} is negative", t);
  return "";
}

/// Rejects rows whose stamp does not increase strictly (warn + drop, docs/formats.md).
class OrderCheck {
 public:
  bool accept(DatasetReader::Impl& impl, const std::string& path, int line, Timestamp t) {
    if (has_last_ && t == last_) {
      impl.warn(WarningKind::kDuplicate, path, line, t,
                fmt::format("duplicate time stamp {} (same as line {}): row dropped", t, last_line_));
      return false;
    }
    if (has_last_ && t < last_) {
      impl.warn(
          WarningKind::kOutOfOrder, path, line, t,
          fmt::format("time stamp {} is earlier than {} on line {}: row dropped", t, last_, last_line_));
      return false;
    }
    has_last_ = true;
    last_ = t;
    last_line_ = line;
    return true;
  }

 private:
  bool has_last_ = false;
  Timestamp last_ = 0;
  int last_line_ = 0;
};

}  // namespace

const char* warningKindName(WarningKind kind) {
  switch (kind) {
    case WarningKind::kMalformedRow:
      return "malformed-row";
    case WarningKind::kNonFinite:
      return "non-finite";
    case WarningKind::kOutOfOrder:
      return "out-of-order";
    case WarningKind::kDuplicate:
      return "duplicate";
    case WarningKind::kMissingImage:
      return "missing-image";
    case WarningKind::kBadImage:
      return "bad-image";
    case WarningKind::kImuGap:
      return "imu-gap";
  }
  return "unknown";
}

void DatasetReader::Impl::warn(WarningKind kind, const std::string& file, int line, Timestamp t_ns,
                               const std::string& what) {
  DatasetWarning w;
  w.kind = kind;
  w.file = file;
  w.line = line;
  w.t_ns = t_ns;
  w.message = line > 0 ? fmt::format("{}:{}: {}", file, line, what) : fmt::format("{}: {}", file, what);
  int& n = logged[static_cast<size_t>(kind)];
  if (logger && n < options.max_logged_warnings) {
    logger->warn("{}", w.message);
    if (++n == options.max_logged_warnings) {
      logger->warn("further '{}' warnings are not logged (see the summary)", warningKindName(kind));
    }
  }
  warnings.push_back(std::move(w));
}

Status DatasetReader::Impl::readNumericTable(const std::string& path, char delim, TimeFormat time,
                                             size_t num_values, size_t& rows_read,
                                             const RowCallback& on_row) {
  LineReader reader(path);
  if (!reader.isOpen()) return Status::Errorf("{}: cannot open file", path);
  std::string_view fields[kMaxFields];
  double values[kMaxFields];
  const size_t expected = num_values + 1;
  OrderCheck order;
  std::string_view line;
  rows_read = 0;
  while (reader.next(line)) {
    if (io_detail::isCommentOrBlank(line)) continue;
    ++rows_read;
    const int ln = reader.lineNumber();
    const size_t n = io_detail::splitFields(line, delim, fields, kMaxFields);
    if (n != expected) {
      warn(WarningKind::kMalformedRow, path, ln, 0,
           fmt::format("expected {} columns, got {}: row skipped", expected, n));
      continue;
    }
    Timestamp t = 0;
    if (const std::string why = parseTime(fields[0], time, t); !why.empty()) {
      warn(WarningKind::kMalformedRow, path, ln, 0, why + ": row skipped");
      continue;
    }
    bool ok = true;
    for (size_t i = 0; i < num_values && ok; ++i) {
      const NumberParse r = io_detail::parseDouble(fields[i + 1], values[i]);
      if (r == NumberParse::kMalformed) {
        warn(WarningKind::kMalformedRow, path, ln, t,
             fields[i + 1].empty()
                 ? fmt::format("column {} is empty: row skipped", i + 2)
                 : fmt::format("column {} '{}' is not a number: row skipped", i + 2, fields[i + 1]));
        ok = false;
      } else if (r == NumberParse::kNonFinite) {
        warn(WarningKind::kNonFinite, path, ln, t,
             fmt::format("column {} '{}' is not finite: row skipped", i + 2, fields[i + 1]));
        ok = false;
      }
    }
    if (!ok || !order.accept(*this, path, ln, t)) continue;
    on_row(t, values, ln);
  }
  if (reader.failed()) return Status::Errorf("{}:{}: read error", path, reader.lineNumber());
  return Status::Ok();
}

Status DatasetReader::Impl::readImageIndex(ImageIndex& index, char delim, TimeFormat time) {
  LineReader reader(index.csv_path);
  if (!reader.isOpen()) return Status::Errorf("{}: cannot open file", index.csv_path);
  const std::string& path = index.csv_path;
  std::string_view fields[4];
  OrderCheck order;
  std::string_view line;
  std::string file_buf = index.dir;  // reused for the existence checks
  index.rows_read = 0;
  while (reader.next(line)) {
    if (io_detail::isCommentOrBlank(line)) continue;
    ++index.rows_read;
    const int ln = reader.lineNumber();
    const size_t n = io_detail::splitFields(line, delim, fields, 4);
    if (n != 2) {
      warn(WarningKind::kMalformedRow, path, ln, 0,
           fmt::format("expected 2 columns (time stamp, file name), got {}: row skipped", n));
      continue;
    }
    if (fields[1].empty()) {
      warn(WarningKind::kMalformedRow, path, ln, 0, "the image file name is empty: row skipped");
      continue;
    }
    Timestamp t = 0;
    if (const std::string why = parseTime(fields[0], time, t); !why.empty()) {
      warn(WarningKind::kMalformedRow, path, ln, 0, why + ": row skipped");
      continue;
    }
    if (!order.accept(*this, path, ln, t)) continue;
    if (options.check_image_files) {
      file_buf.resize(index.dir.size());
      file_buf.append(fields[1]);
      if (!fileExists(file_buf)) {
        warn(WarningKind::kMissingImage, path, ln, t,
             fmt::format("image file {} does not exist: row skipped", file_buf));
        continue;
      }
    }
    index.t_ns.push_back(t);
    index.names.append(fields[1]);
    if (index.names.size() > std::numeric_limits<uint32_t>::max()) {
      return Status::Errorf("{}:{}: too many file name bytes for the index", path, ln);
    }
    index.name_end.push_back(static_cast<uint32_t>(index.names.size()));
    index.line.push_back(static_cast<uint32_t>(ln));
  }
  if (reader.failed()) return Status::Errorf("{}:{}: read error", path, reader.lineNumber());
  return Status::Ok();
}

void DatasetReader::Impl::checkImuGaps(double rate_hz) {
  if (!(rate_hz > 0) || imu_samples.size() < 2) return;
  const double period_ns = 1e9 / rate_hz;
  const double limit_ns = options.imu_gap_factor * period_ns;
  for (size_t i = 1; i < imu_samples.size(); ++i) {
    const Timestamp dt = imu_samples[i].t_ns - imu_samples[i - 1].t_ns;
    if (static_cast<double>(dt) > limit_ns) {
      warn(WarningKind::kImuGap, imu_csv, 0, imu_samples[i - 1].t_ns,
           fmt::format(
               "gap of {:.3f} ms ({:.1f} sample periods) after t = {} ns ({:.3f} s from the start); samples "
               "kept",
               static_cast<double>(dt) * 1e-6, static_cast<double>(dt) / period_ns, imu_samples[i - 1].t_ns,
               toSec(imu_samples[i - 1].t_ns - imu_samples.front().t_ns)));
    }
  }
}

void DatasetReader::Impl::resetCursors() {
  imu_pos = 0;
  range_pos = 0;
  cam_pos.assign(cam_streams.size(), 0);
  depth_pos.assign(depth_streams.size(), 0);
}

// ---------------------------------------------------------------------------------------------

DatasetReader::DatasetReader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) { impl_->resetCursors(); }
DatasetReader::DatasetReader(DatasetReader&&) noexcept = default;
DatasetReader& DatasetReader::operator=(DatasetReader&&) noexcept = default;
DatasetReader::~DatasetReader() = default;

bool DatasetReader::next(Measurement& out) {
  Impl& d = *impl_;
  // Candidates in priority order; the first with the smallest IMU-clock stamp wins (stable
  // ties). Camera and depth stamps stay on their camera's clock in the output; they are merged
  // at t_imu = t_cam + time_offset_ns, where they belong among the IMU samples.
  enum Source { kNone, kImu, kRange, kCam, kDepth };
  Source best = kNone;
  size_t best_stream = 0;
  Timestamp best_t = std::numeric_limits<Timestamp>::max();
  Timestamp best_key = best_t;
  auto consider = [&](Source s, size_t stream, Timestamp t, Timestamp offset) {
    if (best == kNone || t + offset < best_key) {
      best = s;
      best_stream = stream;
      best_t = t;
      best_key = t + offset;
    }
  };
  if (d.imu_pos < d.imu_samples.size()) consider(kImu, 0, d.imu_samples[d.imu_pos].t_ns, 0);
  if (d.range_pos < d.range_samples.size()) consider(kRange, 0, d.range_samples[d.range_pos].t_ns, 0);
  for (size_t i = 0; i < d.cam_streams.size(); ++i) {
    if (d.cam_pos[i] < d.cam_streams[i].t_ns.size()) {
      consider(kCam, i, d.cam_streams[i].t_ns[d.cam_pos[i]], d.cameras[i].time_offset_ns);
    }
  }
  for (size_t i = 0; i < d.depth_streams.size(); ++i) {
    const int cam = d.depth_cams[i].camera_index;
    const Timestamp offset = cam >= 0 ? d.cameras[static_cast<size_t>(cam)].time_offset_ns : 0;
    if (d.depth_pos[i] < d.depth_streams[i].t_ns.size()) consider(kDepth, i, d.depth_streams[i].t_ns[d.depth_pos[i]], offset);
  }
  switch (best) {
    case kNone:
      return false;
    case kImu:
      out = d.imu_samples[d.imu_pos++];
      return true;
    case kRange:
      out = d.range_samples[d.range_pos++];
      return true;
    case kCam: {
      const size_t row = d.cam_pos[best_stream]++;
      out = CameraFrameRef{best_t, static_cast<int>(best_stream), static_cast<uint32_t>(row)};
      return true;
    }
    case kDepth: {
      const size_t row = d.depth_pos[best_stream]++;
      out = DepthFrameRef{best_t, static_cast<int>(best_stream), static_cast<uint32_t>(row)};
      return true;
    }
  }
  return false;
}

bool DatasetReader::nextLoaded(LoadedMeasurement& out) {
  Measurement m;
  while (next(m)) {
    if (const auto* imu = std::get_if<ImuSample>(&m)) {
      out = *imu;
      return true;
    }
    if (const auto* range = std::get_if<RangeSample>(&m)) {
      out = *range;
      return true;
    }
    if (const auto* cam = std::get_if<CameraFrameRef>(&m)) {
      auto frame = loadImage(*cam);
      if (!frame.ok()) continue;  // warned in loadImage
      out = std::move(frame).value();
      return true;
    }
    if (const auto* depth = std::get_if<DepthFrameRef>(&m)) {
      auto frame = loadDepth(*depth);
      if (!frame.ok()) continue;
      out = std::move(frame).value();
      return true;
    }
  }
  return false;
}

void DatasetReader::rewind() { impl_->resetCursors(); }

size_t DatasetReader::size() const {
  size_t n = impl_->imu_samples.size() + impl_->range_samples.size();
  for (const auto& s : impl_->cam_streams) n += s.t_ns.size();
  for (const auto& s : impl_->depth_streams) n += s.t_ns.size();
  return n;
}

Result<ImageFrame> DatasetReader::loadImage(const CameraFrameRef& ref) {
  Impl& d = *impl_;
  if (ref.cam_id < 0 || static_cast<size_t>(ref.cam_id) >= d.cam_streams.size() ||
      ref.row >= d.cam_streams[static_cast<size_t>(ref.cam_id)].t_ns.size()) {
    return Status::Errorf("loadImage: no frame {} in camera {}", ref.row, ref.cam_id);
  }
  const ImageIndex& s = d.cam_streams[static_cast<size_t>(ref.cam_id)];
  const std::string path = s.path(ref.row);
  ImageFrame f;
  f.t_ns = s.t_ns[ref.row];
  f.cam_id = ref.cam_id;
  // 8-bit grey PNG (every camera here): the fast reader, same pixels; else OpenCV. The size a
  // PNG header claims is checked against sensor.yaml before anything is allocated.
  std::string why = d.images.load(path, {s.expect_width, s.expect_height, s.name},
                                  d.options.grayscale ? cv::IMREAD_GRAYSCALE : cv::IMREAD_UNCHANGED, f.image);
  if (!why.empty()) {
    f.image.release();
  } else if (s.expect_width > 0 && (f.image.cols != s.expect_width || f.image.rows != s.expect_height)) {
    why = fmt::format("is {}x{} but {} says {}x{}", f.image.cols, f.image.rows, s.name, s.expect_width,
                      s.expect_height);
  }
  if (!why.empty()) {
    const int line = static_cast<int>(s.line[ref.row]);
    d.warn(WarningKind::kBadImage, s.csv_path, line, f.t_ns,
           fmt::format("image {} {}: frame skipped", path, why));
    return Status::Errorf("{}:{}: image {} {}", s.csv_path, line, path, why);
  }
  return f;
}

Result<DepthFrame> DatasetReader::loadDepth(const DepthFrameRef& ref) {
  Impl& d = *impl_;
  if (ref.depth_id < 0 || static_cast<size_t>(ref.depth_id) >= d.depth_streams.size() ||
      ref.row >= d.depth_streams[static_cast<size_t>(ref.depth_id)].t_ns.size()) {
    return Status::Errorf("loadDepth: no frame {} in depth stream {}", ref.row, ref.depth_id);
  }
  const ImageIndex& s = d.depth_streams[static_cast<size_t>(ref.depth_id)];
  const std::string path = s.path(ref.row);
  DepthFrame f;
  f.t_ns = s.t_ns[ref.row];
  f.depth_id = ref.depth_id;
  f.cam_id = d.depth_cams[static_cast<size_t>(ref.depth_id)].camera_index;
  cv::Mat raw;
  std::string why = d.images.load(path, {s.expect_width, s.expect_height, "the registered camera"},
                                  cv::IMREAD_UNCHANGED, raw);
  if (!why.empty()) {
    // already says why
  } else if (raw.channels() != 1 || (raw.depth() != CV_16U && raw.depth() != CV_32F)) {
    why = fmt::format(
        "has {} channel(s) of OpenCV depth {}; expected one channel of 16-bit unsigned or 32-bit float",
        raw.channels(), raw.depth());
  } else if (s.expect_width > 0 && (raw.cols != s.expect_width || raw.rows != s.expect_height)) {
    why = fmt::format("is {}x{} but the registered camera is {}x{}", raw.cols, raw.rows, s.expect_width,
                      s.expect_height);
  }
  if (!why.empty()) {
    const int line = static_cast<int>(s.line[ref.row]);
    d.warn(WarningKind::kBadImage, s.csv_path, line, f.t_ns,
           fmt::format("depth image {} {}: frame skipped", path, why));
    return Status::Errorf("{}:{}: depth image {} {}", s.csv_path, line, path, why);
  }
  if (raw.depth() == CV_16U) {
    raw.convertTo(f.depth, CV_32F, s.depth_scale);  // 0 stays 0 = no measurement
  } else {
    f.depth = raw.clone();
    // Float images mark "no measurement" as 0, NaN or inf depending on the tool: unify to 0.
    for (int r = 0; r < f.depth.rows; ++r) {
      float* row = f.depth.ptr<float>(r);
      for (int c = 0; c < f.depth.cols; ++c) {
        if (!std::isfinite(row[c]) || row[c] < 0.0f) row[c] = 0.0f;
      }
    }
  }
  return f;
}

std::string DatasetReader::imagePath(const CameraFrameRef& ref) const {
  return impl_->cam_streams.at(static_cast<size_t>(ref.cam_id)).path(ref.row);
}

std::string DatasetReader::depthPath(const DepthFrameRef& ref) const {
  return impl_->depth_streams.at(static_cast<size_t>(ref.depth_id)).path(ref.row);
}

const std::string& DatasetReader::format() const { return impl_->format; }
const std::string& DatasetReader::root() const { return impl_->root; }
const std::vector<CameraCalibration>& DatasetReader::cameras() const { return impl_->cameras; }
const std::optional<ImuCalibration>& DatasetReader::imu() const { return impl_->imu; }
const std::vector<DepthCalibration>& DatasetReader::depthCameras() const { return impl_->depth_cams; }
const std::optional<RangeCalibration>& DatasetReader::rangefinder() const { return impl_->range; }
const std::vector<GroundTruthSource>& DatasetReader::groundTruth() const { return impl_->ground_truth; }
const std::vector<ImuSample>& DatasetReader::imuSamples() const { return impl_->imu_samples; }
const std::vector<RangeSample>& DatasetReader::rangeSamples() const { return impl_->range_samples; }
const std::vector<std::pair<Timestamp, Eigen::Vector3d>>& DatasetReader::accelerometerSamples() const {
  return impl_->accel_samples;
}
const std::vector<Timestamp>& DatasetReader::imageTimes(int cam_id) const {
  return impl_->cam_streams.at(static_cast<size_t>(cam_id)).t_ns;
}
const std::vector<Timestamp>& DatasetReader::depthTimes(int depth_id) const {
  return impl_->depth_streams.at(static_cast<size_t>(depth_id)).t_ns;
}

std::vector<StreamSummary> DatasetReader::streams() const {
  const Impl& d = *impl_;
  std::vector<StreamSummary> out;
  auto add = [&](const std::string& name, const std::string& file, size_t rows, size_t count, Timestamp first,
                 Timestamp last) {
    out.push_back(StreamSummary{name, file, rows, count, first, last});
  };
  if (!d.imu_csv.empty()) {
    const auto& s = d.imu_samples;
    add(d.imu ? d.imu->name : "imu", d.imu_csv, d.imu_rows_read, s.size(), s.empty() ? 0 : s.front().t_ns,
        s.empty() ? 0 : s.back().t_ns);
  }
  for (const auto& s : d.cam_streams) {
    add(s.name, s.csv_path, s.rows_read, s.t_ns.size(), s.t_ns.empty() ? 0 : s.t_ns.front(),
        s.t_ns.empty() ? 0 : s.t_ns.back());
  }
  for (const auto& s : d.depth_streams) {
    add(s.name, s.csv_path, s.rows_read, s.t_ns.size(), s.t_ns.empty() ? 0 : s.t_ns.front(),
        s.t_ns.empty() ? 0 : s.t_ns.back());
  }
  if (!d.range_csv.empty()) {
    const auto& s = d.range_samples;
    add(d.range ? d.range->name : "range", d.range_csv, d.range_rows_read, s.size(),
        s.empty() ? 0 : s.front().t_ns, s.empty() ? 0 : s.back().t_ns);
  }
  return out;
}

const std::vector<DatasetWarning>& DatasetReader::warnings() const { return impl_->warnings; }

size_t DatasetReader::warningCount(WarningKind kind) const {
  return static_cast<size_t>(std::count_if(impl_->warnings.begin(), impl_->warnings.end(),
                                           [kind](const DatasetWarning& w) { return w.kind == kind; }));
}

std::string DatasetReader::warningSummary() const {
  std::string out;
  for (int k = 0; k <= static_cast<int>(WarningKind::kImuGap); ++k) {
    const auto kind = static_cast<WarningKind>(k);
    std::vector<std::string> files;
    size_t n = 0;
    for (const auto& w : impl_->warnings) {
      if (w.kind != kind) continue;
      ++n;
      if (std::find(files.begin(), files.end(), w.file) == files.end()) files.push_back(w.file);
    }
    if (n == 0) continue;
    out += fmt::format("{}: {} ({})\n", warningKindName(kind), n, fmt::join(files, ", "));
  }
  return out;
}

}  // namespace msvio
