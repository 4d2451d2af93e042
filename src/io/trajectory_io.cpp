#include "msvio/io/trajectory_io.h"

#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>

#include <fmt/format.h>

#include "msvio/core/logging.h"

namespace msvio::io {
namespace {

constexpr std::size_t kMaxLoggedWarnings = 10;

/// The largest trajectory, covariance, states.csv or ground-truth file the readers here accept:
/// 1 GiB (docs/formats.md, "Bad input"). An hour of EuRoC state ground truth (~183 B a row at
/// 200 Hz) is ~130 MB, all of an hour-long `msvio run`'s trajectories and covariances ~60 MB; a
/// larger regular file is refused before it is read rather than filling memory line by line.
constexpr std::uintmax_t kMaxTrajectoryFileBytes = std::uintmax_t{1} << 30;

/// Collects warnings for one file; logs the first few so a bad file does not flood stderr.
class WarningSink {
 public:
  WarningSink(std::string path, ReadReport* report) : path_(std::move(path)), report_(report) {}
  void warn(std::size_t line, const std::string& why) {
    std::string msg = fmt::format("{}:{}: {}", path_, line, why);
    if (count_ < kMaxLoggedWarnings) {
      getLogger("io")->warn("{}", msg);
    } else if (count_ == kMaxLoggedWarnings) {
      getLogger("io")->warn("{}: more warnings suppressed (see the read report)", path_);
    }
    ++count_;
    if (report_ != nullptr) report_->warnings.push_back(std::move(msg));
  }
  ReadReport& counts() { return report_ != nullptr ? *report_ : local_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  ReadReport* report_;
  ReadReport local_;
  std::size_t count_ = 0;
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

/// Splits on blanks and commas (TUM files are blank-separated, EuRoC CSV comma-separated).
std::vector<std::string> splitFields(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ',' || c == ' ' || c == '\t' || c == '\r' || c == '\n') {
      if (!cur.empty()) out.push_back(cur);
      cur.clear();
    } else {
      cur.push_back(c);
    }
  }
  if (!cur.empty()) out.push_back(cur);
  return out;
}

/// Parses a finite double occupying the whole token.
bool parseDouble(const std::string& s, double* x) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || errno == ERANGE || !std::isfinite(v)) return false;
  *x = v;
  return true;
}

/// Parses an integer nanosecond stamp occupying the whole token.
bool parseInt64(const std::string& s, Timestamp* t) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (end != s.c_str() + s.size() || errno == ERANGE) return false;
  *t = static_cast<Timestamp>(v);
  return true;
}

/// Parses fields [first, first+n) as doubles; on failure names the bad column.
bool parseDoubles(const std::vector<std::string>& f, std::size_t first, std::size_t n, double* out,
                  std::string* why) {
  for (std::size_t i = 0; i < n; ++i) {
    if (!parseDouble(f[first + i], &out[i])) {
      *why = fmt::format("column {}: '{}' is not a finite number", first + i + 1, f[first + i]);
      return false;
    }
  }
  return true;
}

/// Unit quaternion from parsed components; rejects near-zero or far-from-unit norms.
bool makeQuaternion(double w, double x, double y, double z, Eigen::Quaterniond* q, std::string* why) {
  const double n = std::sqrt(w * w + x * x + y * y + z * z);
  if (!(n > 0.5 && n < 1.5)) {
    *why = fmt::format("quaternion norm {} is not close to 1", n);
    return false;
  }
  *q = Eigen::Quaterniond(w / n, x / n, y / n, z / n);
  return true;
}

/// Parses a standard deviation column (1-based `column` for the message): a finite value >= 0, or
/// "nan" (no covariance there). False with the reason in *why otherwise.
bool parseSigma(const std::string& field, std::size_t column, double* sigma, std::string* why) {
  if (field == "nan" || field == "NaN") {
    *sigma = std::nan("");
    return true;
  }
  if (parseDouble(field, sigma) && *sigma >= 0) return true;
  *why = fmt::format("column {}: '{}' is not a standard deviation", column, field);
  return false;
}

/// Parses a row's time stamp [s]. Malformed: warns and the row is skipped. Beyond the int64
/// nanosecond range (year 2262): the first such row becomes the file's error, set in
/// `range_error` — that is a unit mistake (e.g. nanoseconds in a seconds column) that would
/// otherwise drop every row or, before this check, wrap to negative stamps.
bool parseStamp(const std::string& field, std::size_t line, Timestamp* t, WarningSink& sink,
                std::string& range_error) {
  bool out_of_range = false;
  if (parseSecondsToNs(field, t, &out_of_range)) return true;
  if (out_of_range) {
    if (range_error.empty()) {
      range_error = fmt::format(
          "{}:{}: time stamp '{}' is out of range: more than 9223372036.854775807 s (the int64 nanosecond "
          "limit); stamps here are in seconds",
          sink.path(), line, field);
    }
    return false;
  }
  ++sink.counts().rows_malformed;
  sink.warn(line, fmt::format("time stamp '{}' is not a number; line skipped", field));
  return false;
}

/// Drops a stamp that does not strictly increase; returns true when it is accepted.
bool acceptStamp(Timestamp t, bool have_last, Timestamp last, std::size_t line, WarningSink& sink) {
  if (!have_last || t > last) return true;
  if (t == last) {
    ++sink.counts().rows_duplicate;
    sink.warn(line, fmt::format("duplicate time stamp {} s, row dropped", formatNsAsSeconds(t)));
  } else {
    ++sink.counts().rows_unsorted;
    sink.warn(line, fmt::format("time stamp {} s is earlier than the previous {} s, row dropped",
                                formatNsAsSeconds(t), formatNsAsSeconds(last)));
  }
  return false;
}

Status openForRead(const std::string& path, std::ifstream& in) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (!fs::exists(st)) return Status::Errorf("{}: file does not exist", path);
  if (fs::is_directory(st)) return Status::Errorf("{}: is a directory, expected a file", path);
  if (fs::is_regular_file(st)) {
    const std::uintmax_t size = fs::file_size(path, ec);
    if (!ec && size > kMaxTrajectoryFileBytes) {
      return Status::Errorf("{}: is {} bytes, more than the {} bytes (1 GiB) a trajectory or ground-truth file may have",
                            path, size, kMaxTrajectoryFileBytes);
    }
  } else if (!fs::is_fifo(st)) {
    // A device (/dev/zero) or socket has no size to check and may never end.
    return Status::Errorf("{}: is not a regular file (a device or socket)", path);
  }
  in.open(path);
  if (!in) return Status::Errorf("{}: cannot open for reading", path);
  return Status::Ok();
}

/// Reads a line-oriented file, calling row(line_no, fields) for each non-comment, non-empty line.
template <typename RowFn>
Status forEachRow(const std::string& path, RowFn&& row) {
  std::ifstream in;
  if (Status s = openForRead(path, in); !s.ok()) return s;
  std::string line;
  std::size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    row(line_no, splitFields(t));
  }
  if (in.bad()) return Status::Errorf("{}: read error after line {}", path, line_no);
  return Status::Ok();
}

/// Flushes and closes a written file; an error names it when any write failed.
}  // namespace

Status closeOutputStream(std::ofstream& out, const std::string& path) {
  errno = 0;
  out.flush();
  const bool ok = static_cast<bool>(out);
  const std::string reason = errno != 0 ? std::string(": ") + std::strerror(errno) : std::string();
  out.close();
  if (!ok || out.fail()) return Status::Errorf("{}: write failed{}", path, reason);
  return Status::Ok();
}

bool parseSecondsToNs(const std::string& text_in, Timestamp* t_ns, bool* out_of_range) {
  if (out_of_range) *out_of_range = false;
  auto tooLarge = [&] {
    if (out_of_range) *out_of_range = true;
    return false;
  };
  const std::string text = trim(text_in);
  if (text.empty()) return false;
  // Exponent notation: go through double (sub-ns exactness is not expected there). 9.2e9 s is
  // below the int64 limit of 9223372036.854775807 s, so fromSec cannot overflow.
  if (text.find_first_of("eEnNiI") != std::string::npos) {
    double s = 0.0;
    if (!parseDouble(text, &s)) return false;
    if (std::fabs(s) > 9.2e9) return tooLarge();
    *t_ns = fromSec(s);
    return true;
  }
  std::size_t i = 0;
  bool negative = false;
  if (text[i] == '+' || text[i] == '-') {
    negative = text[i] == '-';
    ++i;
  }
  // The magnitude is accumulated in uint64 and checked against 2^63 - 1 ns at every step that
  // can exceed it, so no intermediate value overflows (a guard on `whole` alone let
  // 9300000000.0 through to a negative product).
  constexpr uint64_t kMaxNs = static_cast<uint64_t>(std::numeric_limits<int64_t>::max());
  constexpr uint64_t kMaxWhole = kMaxNs / 1'000'000'000ULL;  // 9223372036
  uint64_t whole = 0;
  uint64_t frac = 0;
  int frac_digits = 0;
  bool any_digit = false;
  bool too_large = false;
  bool round_up = false;
  for (; i < text.size() && text[i] != '.'; ++i) {
    if (text[i] < '0' || text[i] > '9') return false;
    any_digit = true;
    if (too_large) continue;  // keep checking the syntax: garbage is "malformed", not "too large"
    whole = whole * 10 + static_cast<uint64_t>(text[i] - '0');
    too_large = whole > kMaxWhole;
  }
  if (i < text.size()) {  // text[i] == '.'
    ++i;
    for (; i < text.size(); ++i) {
      if (text[i] < '0' || text[i] > '9') return false;
      any_digit = true;
      if (frac_digits < 9) {
        frac = frac * 10 + static_cast<uint64_t>(text[i] - '0');
        ++frac_digits;
      } else if (frac_digits == 9) {
        round_up = text[i] >= '5';
        ++frac_digits;
      }
    }
  }
  if (!any_digit) return false;
  if (too_large) return tooLarge();
  for (int d = std::min(frac_digits, 9); d < 9; ++d) frac *= 10;
  // whole <= kMaxWhole, so whole * 1e9 <= kMaxNs; the fraction may still pass the limit.
  const uint64_t ns = whole * 1'000'000'000ULL;
  const uint64_t rest = frac + (round_up ? 1 : 0);
  if (rest > kMaxNs - ns) return tooLarge();
  const auto magnitude = static_cast<int64_t>(ns + rest);
  *t_ns = negative ? -magnitude : magnitude;
  return true;
}

std::string formatNsAsSeconds(Timestamp t_ns) {
  const bool negative = t_ns < 0;
  const uint64_t a = negative ? static_cast<uint64_t>(-(t_ns + 1)) + 1 : static_cast<uint64_t>(t_ns);
  return fmt::format("{}{}.{:09d}", negative ? "-" : "", a / 1'000'000'000ULL, a % 1'000'000'000ULL);
}

Result<Trajectory> readTumTrajectory(const std::string& path, ReadReport* report) {
  WarningSink sink(path, report);
  Trajectory traj;
  std::string range_error;
  const Status s = forEachRow(path, [&](std::size_t line, const std::vector<std::string>& f) {
    if (f.size() != 8) {
      ++sink.counts().rows_malformed;
      sink.warn(line, fmt::format("expected 8 columns 't x y z qx qy qz qw', got {}; line skipped", f.size()));
      return;
    }
    Timestamp t = 0;
    if (!parseStamp(f[0], line, &t, sink, range_error)) return;
    double v[7];
    std::string why;
    Eigen::Quaterniond q;
    if (!parseDoubles(f, 1, 7, v, &why) || !makeQuaternion(v[6], v[3], v[4], v[5], &q, &why)) {
      ++sink.counts().rows_malformed;
      sink.warn(line, why + "; line skipped");
      return;
    }
    if (!acceptStamp(t, !traj.empty(), traj.empty() ? 0 : traj.back().t_ns, line, sink)) return;
    traj.push_back({t, Pose(q, Eigen::Vector3d(v[0], v[1], v[2]))});
  });
  if (!s.ok()) return s;
  if (!range_error.empty()) return Status::Error(range_error);
  if (traj.empty()) return Status::Errorf("{}: no valid trajectory row", path);
  sink.counts().rows_accepted = traj.size();
  return traj;
}

Result<TumTrajectoryWriter> TumTrajectoryWriter::open(const std::string& path,
                                                      const std::string& header_comment) {
  std::ofstream out(path);
  if (!out) return Status::Errorf("{}: cannot open for writing", path);
  if (!header_comment.empty()) out << "# " << header_comment << "\n";
  out << "# t[s] x[m] y[m] z[m] qx qy qz qw\n";
  return TumTrajectoryWriter(path, std::move(out));
}

void TumTrajectoryWriter::write(const StampedPose& sp) {
  const auto& p = sp.pose.p;
  const auto& q = sp.pose.q;
  line_.clear();
  // "{}" of a double is its shortest round-trip form.
  fmt::format_to(std::back_inserter(line_), "{} {} {} {} {} {} {} {}\n", formatNsAsSeconds(sp.t_ns), p.x(),
                 p.y(), p.z(), q.x(), q.y(), q.z(), q.w());
  out_.write(line_.data(), static_cast<std::streamsize>(line_.size()));
}

Status TumTrajectoryWriter::close() { return closeOutputStream(out_, path_); }

Status writeTumTrajectory(const std::string& path, const Trajectory& trajectory,
                          const std::string& header_comment) {
  auto w = TumTrajectoryWriter::open(path, header_comment);
  if (!w.ok()) return w.status();
  for (const auto& sp : trajectory) w->write(sp);
  return w->close();
}

Result<CovarianceSeries> readCovariance(const std::string& path, ReadReport* report) {
  WarningSink sink(path, report);
  CovarianceSeries series;
  std::string range_error;
  const Status s = forEachRow(path, [&](std::size_t line, const std::vector<std::string>& f) {
    if (f.size() != 22) {
      ++sink.counts().rows_malformed;
      sink.warn(line, fmt::format("expected 22 columns (t + 21 upper-triangle entries), got {}; line skipped",
                                  f.size()));
      return;
    }
    Timestamp t = 0;
    if (!parseStamp(f[0], line, &t, sink, range_error)) return;
    double v[21];
    std::string why;
    if (!parseDoubles(f, 1, 21, v, &why)) {
      ++sink.counts().rows_malformed;
      sink.warn(line, why + "; line skipped");
      return;
    }
    StampedCovariance c;
    c.t_ns = t;
    int k = 0;
    for (int r = 0; r < 6; ++r) {
      for (int col = r; col < 6; ++col) {
        c.cov(r, col) = v[k];
        c.cov(col, r) = v[k];
        ++k;
      }
    }
    if ((c.cov.diagonal().array() < 0.0).any()) {
      ++sink.counts().rows_malformed;
      sink.warn(line, "negative variance on the diagonal; line skipped");
      return;
    }
    if (!acceptStamp(t, !series.empty(), series.empty() ? 0 : series.back().t_ns, line, sink)) return;
    series.push_back(c);
  });
  if (!s.ok()) return s;
  if (!range_error.empty()) return Status::Error(range_error);
  if (series.empty()) return Status::Errorf("{}: no valid covariance row", path);
  sink.counts().rows_accepted = series.size();
  return series;
}

Result<CovarianceWriter> CovarianceWriter::open(const std::string& path, const std::string& header_comment) {
  std::ofstream out(path);
  if (!out) return Status::Errorf("{}: cannot open for writing", path);
  if (!header_comment.empty()) out << "# " << header_comment << "\n";
  out << "# t[s] then the upper triangle (row by row) of the 6x6 covariance of [dp_world(3) [m], "
         "dtheta_body(3) [rad]]: c00 c01 c02 c03 c04 c05 c11 c12 ... c55\n";
  return CovarianceWriter(path, std::move(out));
}

void CovarianceWriter::write(Timestamp t_ns, const Eigen::Matrix<double, 6, 6>& cov) {
  line_.clear();
  fmt::format_to(std::back_inserter(line_), "{}", formatNsAsSeconds(t_ns));
  for (int r = 0; r < 6; ++r) {
    for (int col = r; col < 6; ++col) fmt::format_to(std::back_inserter(line_), " {}", cov(r, col));
  }
  line_.push_back('\n');
  out_.write(line_.data(), static_cast<std::streamsize>(line_.size()));
}

Status CovarianceWriter::close() { return closeOutputStream(out_, path_); }

Result<StateWriter> StateWriter::open(const std::string& path) {
  std::ofstream out(path);
  if (!out) return Status::Errorf("{}: cannot open for writing", path);
  out << "#timestamp [ns], p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
         "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], "
         "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2], "
         "sigma_p_x [m], sigma_p_y [m], sigma_p_z [m], sigma_theta_x [rad], sigma_theta_y [rad], sigma_theta_z [rad], "
         "sigma_v_x [m s^-1], sigma_v_y [m s^-1], sigma_v_z [m s^-1], sigma_b_w_x [rad s^-1], sigma_b_w_y [rad s^-1], "
         "sigma_b_w_z [rad s^-1], sigma_b_a_x [m s^-2], sigma_b_a_y [m s^-2], sigma_b_a_z [m s^-2]\n";
  return StateWriter(path, std::move(out));
}

void StateWriter::write(const StampedState& s) {
  line_.clear();
  auto out = std::back_inserter(line_);
  fmt::format_to(out, "{},{},{},{},{},{},{},{}", s.t_ns, s.pose.p.x(), s.pose.p.y(), s.pose.p.z(), s.pose.q.w(),
                 s.pose.q.x(), s.pose.q.y(), s.pose.q.z());
  for (const Eigen::Vector3d* v : {&s.v, &s.b_w, &s.b_a}) fmt::format_to(out, ",{},{},{}", v->x(), v->y(), v->z());
  for (int i = 0; i < 15; ++i) fmt::format_to(out, ",{}", s.sigma(i));
  line_.push_back('\n');
  out_.write(line_.data(), static_cast<std::streamsize>(line_.size()));
}

Status StateWriter::close() { return closeOutputStream(out_, path_); }

Result<CalibrationWriter> CalibrationWriter::open(const std::string& path) {
  std::ofstream out(path);
  if (!out) return Status::Errorf("{}: cannot open for writing", path);
  out << "#timestamp [ns], camera, p_BC_x [m], p_BC_y [m], p_BC_z [m], q_BC_w [], q_BC_x [], q_BC_y [], "
         "q_BC_z [], "
         "time_offset [s], sigma_p_x [m], sigma_p_y [m], sigma_p_z [m], sigma_theta_x [rad], sigma_theta_y "
         "[rad], "
         "sigma_theta_z [rad], sigma_time_offset [s], acc_scale_x [], acc_scale_y [], acc_scale_z [], "
         "sigma_acc_scale_x [], sigma_acc_scale_y [], sigma_acc_scale_z []";
  for (const char* prefix : {"", "sigma_"}) {
    for (const char* entry : kAccIntrinsicsNames) out << ", " << prefix << "L_a_" << entry << " []";
    for (const char* entry : kGyroIntrinsicsNames) out << ", " << prefix << "L_w_" << entry << " []";
  }
  out << "\n";
  return CalibrationWriter(path, std::move(out));
}

void CalibrationWriter::write(Timestamp t_ns, const std::string& camera, const CameraCalibrationEstimate& c,
                              const Eigen::Vector3d& acc_scale, const Eigen::Vector3d& acc_scale_sigma,
                              const ImuIntrinsicsEstimate& imu_intrinsics) {
  line_.clear();
  auto out = std::back_inserter(line_);
  const Eigen::Quaterniond q = c.T_ic.q.normalized();
  fmt::format_to(out, "{},{},{},{},{},{},{},{},{},{}", t_ns, camera, c.T_ic.p.x(), c.T_ic.p.y(), c.T_ic.p.z(), q.w(),
                 q.x(), q.y(), q.z(), c.time_offset_s);
  for (int i = 0; i < 7; ++i) fmt::format_to(out, ",{}", c.sigma(i));
  for (const Eigen::Vector3d* v : {&acc_scale, &acc_scale_sigma}) fmt::format_to(out, ",{},{},{}", v->x(), v->y(), v->z());
  const ImuIntrinsicsVector l = (ImuIntrinsicsVector() << accIntrinsicsVector(imu_intrinsics.L_a),
                                 gyroIntrinsicsVector(imu_intrinsics.L_w))
                                    .finished();  // (B.50)-(B.51)
  for (const ImuIntrinsicsVector* v : {&l, &imu_intrinsics.sigma}) {
    for (int i = 0; i < kImuIntrinsicsDim; ++i) fmt::format_to(out, ",{}", (*v)(i));
  }
  line_.push_back('\n');
  out_.write(line_.data(), static_cast<std::streamsize>(line_.size()));
}

Status CalibrationWriter::close() { return closeOutputStream(out_, path_); }

namespace {

/// Parses the fields of one calibration.csv row into *c; returns why it is malformed, or "".
std::string parseCalibrationRow(const std::vector<std::string>& f, StampedCalibration* c) {
  constexpr std::size_t kCameraColumns = 23, kColumns = kCameraColumns + 2 * kImuIntrinsicsDim;
  if (f.size() != kColumns && f.size() != kCameraColumns)
    return fmt::format("expected {} columns (calibration.csv; {} before the IMU intrinsics), got {}",
                       kColumns, kCameraColumns, f.size());
  if (!parseInt64(f[0], &c->t_ns)) return fmt::format("time stamp '{}' is not an integer [ns]", f[0]);
  c->camera = f[1];
  double v[8], s[3];
  std::string why;
  Eigen::Quaterniond q;
  if (!parseDoubles(f, 2, 8, v, &why) || !makeQuaternion(v[3], v[4], v[5], v[6], &q, &why)) return why;
  c->estimate.T_ic = Pose(q, Eigen::Vector3d(v[0], v[1], v[2]));
  c->estimate.time_offset_s = v[7];
  for (std::size_t i = 0; i < 7; ++i) {
    if (!parseSigma(f[10 + i], 11 + i, &c->estimate.sigma(static_cast<int>(i)), &why)) return why;
  }
  if (!parseDoubles(f, 17, 3, s, &why)) return why;
  c->acc_scale = Eigen::Vector3d(s[0], s[1], s[2]);
  for (std::size_t i = 0; i < 3; ++i) {
    if (!parseSigma(f[20 + i], 21 + i, &c->acc_scale_sigma(static_cast<int>(i)), &why)) return why;
  }
  if (f.size() == kCameraColumns) return "";
  double l[kImuIntrinsicsDim];
  if (!parseDoubles(f, kCameraColumns, kImuIntrinsicsDim, l, &why)) return why;
  const ImuIntrinsicsVector lv = Eigen::Map<const ImuIntrinsicsVector>(l);
  c->imu_intrinsics.L_a = accIntrinsicsMatrix(lv.head<kAccIntrinsicsDim>());
  c->imu_intrinsics.L_w = gyroIntrinsicsMatrix(lv.tail<kGyroIntrinsicsDim>());
  for (std::size_t i = 0; i < kImuIntrinsicsDim; ++i) {
    const std::size_t col = kCameraColumns + kImuIntrinsicsDim + i;
    if (!parseSigma(f[col], col + 1, &c->imu_intrinsics.sigma(static_cast<int>(i)), &why)) return why;
  }
  c->has_imu_intrinsics = true;
  return "";
}

}  // namespace

Result<std::vector<StampedCalibration>> readCalibration(const std::string& path, ReadReport* report) {
  WarningSink sink(path, report);
  std::vector<StampedCalibration> rows;
  std::map<std::string, Timestamp> last_stamp;  // per camera: the file has one row per keyframe and camera
  const Status s = forEachRow(path, [&](std::size_t line, const std::vector<std::string>& f) {
    StampedCalibration c;
    if (const std::string why = parseCalibrationRow(f, &c); !why.empty()) {
      ++sink.counts().rows_malformed;
      sink.warn(line, why + "; line skipped");
      return;
    }
    const auto last = last_stamp.find(c.camera);
    if (!acceptStamp(c.t_ns, last != last_stamp.end(), last != last_stamp.end() ? last->second : 0, line, sink)) {
      return;
    }
    last_stamp[c.camera] = c.t_ns;
    rows.push_back(std::move(c));
  });
  if (!s.ok()) return s;
  if (rows.empty()) return Status::Errorf("{}: no valid calibration.csv row", path);
  sink.counts().rows_accepted = rows.size();
  return rows;
}

Result<std::vector<StampedState>> readStates(const std::string& path, ReadReport* report) {
  WarningSink sink(path, report);
  std::ifstream in;
  if (Status s = openForRead(path, in); !s.ok()) return s;
  std::vector<StampedState> out;
  std::string line;
  std::size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    const std::vector<std::string> f = splitFields(t);
    if (f.size() != 32) {
      ++sink.counts().rows_malformed;
      sink.warn(line_no, fmt::format("expected 32 columns (states.csv), got {}; line skipped", f.size()));
      continue;
    }
    StampedState s;
    double v[16];
    std::string why;
    Eigen::Quaterniond q;
    if (!parseInt64(f[0], &s.t_ns)) {
      why = fmt::format("time stamp '{}' is not an integer [ns]", f[0]);
    } else if (parseDoubles(f, 1, 16, v, &why) && makeQuaternion(v[3], v[4], v[5], v[6], &q, &why)) {
      for (std::size_t i = 0; i < 15; ++i) {
        if (!parseSigma(f[17 + i], 18 + i, &s.sigma(static_cast<int>(i)), &why)) break;
      }
    }
    if (!why.empty()) {
      ++sink.counts().rows_malformed;
      sink.warn(line_no, why + "; line skipped");
      continue;
    }
    if (!acceptStamp(s.t_ns, !out.empty(), out.empty() ? 0 : out.back().t_ns, line_no, sink)) continue;
    s.pose = Pose(q, Eigen::Vector3d(v[0], v[1], v[2]));
    s.v = Eigen::Vector3d(v[7], v[8], v[9]);
    s.b_w = Eigen::Vector3d(v[10], v[11], v[12]);
    s.b_a = Eigen::Vector3d(v[13], v[14], v[15]);
    out.push_back(s);
  }
  if (in.bad()) return Status::Errorf("{}: read error after line {}", path, line_no);
  if (out.empty()) return Status::Errorf("{}: no valid states.csv row", path);
  sink.counts().rows_accepted = out.size();
  return out;
}

Status writeCovariance(const std::string& path, const CovarianceSeries& covariances,
                       const std::string& header_comment) {
  auto w = CovarianceWriter::open(path, header_comment);
  if (!w.ok()) return w.status();
  for (const auto& c : covariances) w->write(c.t_ns, c.cov);
  return w->close();
}

Result<GroundTruth> readEurocGroundTruth(const std::string& path, ReadReport* report) {
  WarningSink sink(path, report);
  std::ifstream in;
  if (Status s = openForRead(path, in); !s.ok()) return s;
  GroundTruth gt;
  std::size_t columns = 0;  // 17 state (32: msvio states.csv), 8 vicon, 4 leica; 0 = not known yet
  std::string line;
  std::size_t line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string t = trim(line);
    if (t.empty()) continue;
    if (t[0] == '#') {
      if (columns == 0 && gt.poses.empty()) {
        if (t.find("sigma_p_x") != std::string::npos) {
          columns = 32;  // msvio states.csv: the state layout plus 15 σ columns
        } else if (t.find("v_RS_R_x") != std::string::npos) {
          columns = 17;
        } else if (t.find("q_RS_w") != std::string::npos) {
          columns = 8;
        } else if (t.find("p_RS_R_x") != std::string::npos) {
          columns = 4;
        }
      }
      continue;
    }
    const std::vector<std::string> f = splitFields(t);
    if (columns == 0) {
      if (f.size() != 17 && f.size() != 8 && f.size() != 4) {
        ++sink.counts().rows_malformed;
        sink.warn(line_no, fmt::format("{} columns match no EuRoC ground-truth format (17, 8 or 4); line skipped",
                                       f.size()));
        continue;
      }
      columns = f.size();
    }
    if (f.size() != columns) {
      ++sink.counts().rows_malformed;
      sink.warn(line_no, fmt::format("expected {} columns, got {}; line skipped", columns, f.size()));
      continue;
    }
    Timestamp stamp = 0;
    if (!parseInt64(f[0], &stamp)) {
      ++sink.counts().rows_malformed;
      sink.warn(line_no, fmt::format("time stamp '{}' is not an integer [ns]; line skipped", f[0]));
      continue;
    }
    double v[16];
    std::string why;
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    if (!parseDoubles(f, 1, std::min<std::size_t>(columns - 1, 16), v, &why) ||
        (columns >= 8 && !makeQuaternion(v[3], v[4], v[5], v[6], &q, &why))) {
      ++sink.counts().rows_malformed;
      sink.warn(line_no, why + "; line skipped");
      continue;
    }
    if (!acceptStamp(stamp, !gt.poses.empty(), gt.poses.empty() ? 0 : gt.poses.back().t_ns, line_no, sink)) {
      continue;
    }
    gt.poses.push_back({stamp, Pose(q, Eigen::Vector3d(v[0], v[1], v[2]))});
    if (columns >= 17) {
      gt.velocity.emplace_back(v[7], v[8], v[9]);
      gt.gyro_bias.emplace_back(v[10], v[11], v[12]);
      gt.acc_bias.emplace_back(v[13], v[14], v[15]);
    }
  }
  if (in.bad()) return Status::Errorf("{}: read error after line {}", path, line_no);
  if (gt.poses.empty()) return Status::Errorf("{}: no valid ground-truth row", path);
  gt.has_rotation = columns != 4;
  gt.format = columns == 32   ? "msvio-states"
              : columns == 17 ? "euroc-state"
                              : (columns == 8 ? "euroc-vicon" : "euroc-leica");
  sink.counts().rows_accepted = gt.poses.size();
  return gt;
}

Result<GroundTruth> readGroundTruth(const std::string& path, ReadReport* report) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    const fs::path dir(path);
    for (const char* prefix : {"", "mav0/"}) {
      for (const char* sensor : {"state_groundtruth_estimate0", "vicon0", "leica0"}) {
        const fs::path candidate = dir / (std::string(prefix) + sensor) / "data.csv";
        if (fs::is_regular_file(candidate, ec)) return readEurocGroundTruth(candidate.string(), report);
      }
    }
    if (fs::is_regular_file(dir / "data.csv", ec)) return readEurocGroundTruth((dir / "data.csv").string(), report);
    if (fs::is_regular_file(dir / "groundtruth.txt", ec)) return readGroundTruth((dir / "groundtruth.txt").string(), report);
    return Status::Errorf("{}: directory holds no state_groundtruth_estimate0/, vicon0/ or leica0/ data.csv", path);
  }
  std::ifstream in;
  if (Status s = openForRead(path, in); !s.ok()) return s;
  // Detect from the first data line: EuRoC rows are comma-separated with an integer ns stamp.
  std::string line;
  bool euroc = false;
  while (std::getline(in, line)) {
    const std::string t = trim(line);
    if (t.empty()) continue;
    if (t[0] == '#') {
      if (t.find("p_RS_R_x") != std::string::npos) {
        euroc = true;
        break;
      }
      continue;
    }
    const auto comma = t.find(',');
    Timestamp stamp = 0;
    euroc = comma != std::string::npos && parseInt64(trim(t.substr(0, comma)), &stamp);
    break;
  }
  in.close();
  if (euroc) return readEurocGroundTruth(path, report);
  Result<Trajectory> tum = readTumTrajectory(path, report);
  if (!tum.ok()) return tum.status();
  GroundTruth gt;
  gt.poses = std::move(tum).value();
  gt.format = "tum";
  return gt;
}

}  // namespace msvio::io
