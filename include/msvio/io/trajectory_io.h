#pragma once
/// @file Trajectory files: TUM trajectories, the msvio pose-covariance side file, and EuRoC /
/// ASL ground truth (state_groundtruth_estimate0, vicon0, leica0). See docs/eval.md.
///
/// Bad input policy (same for every reader here):
///  - missing or unreadable file → error Status naming the file;
///  - malformed line, wrong column count, NaN/inf value, degenerate quaternion → warning
///    "file:line: why", the line is skipped;
///  - time stamp not strictly after the previous accepted one (unsorted or duplicate) →
///    warning, the line is dropped;
///  - a file with no valid row at all → error Status.
/// Warnings are logged through the "io" logger (the first few per file) and all of them are
/// returned in the optional ReadReport.

#include <cmath>
#include <cstddef>
#include <fstream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "msvio/core/pose.h"
#include "msvio/core/status.h"
#include "msvio/core/time.h"
#include "msvio/sensors/calibration.h"
#include "msvio/sensors/imu_intrinsics.h"

namespace msvio::io {

/// What a reader skipped or dropped, and why (one message per affected line).
struct ReadReport {
  std::size_t rows_accepted = 0;      ///< data rows returned
  std::size_t rows_malformed = 0;     ///< skipped: wrong column count, parse error, NaN/inf
  std::size_t rows_unsorted = 0;      ///< dropped: stamp earlier than the previous row
  std::size_t rows_duplicate = 0;     ///< dropped: stamp equal to the previous row
  std::vector<std::string> warnings;  ///< "file:line: message"
};

/// A 6x6 pose covariance at a time stamp, ordered [δp, δθ]: δp is the world-frame position
/// perturbation [m] (p = p̂ + δp) and δθ the body-frame right rotation perturbation [rad]
/// (R = R̂ Exp(δθ), thesis 3.5.3). Units [m^2], [m rad], [rad^2].
struct StampedCovariance {
  Timestamp t_ns = 0;
  Eigen::Matrix<double, 6, 6> cov = Eigen::Matrix<double, 6, 6>::Zero();
};
using CovarianceSeries = std::vector<StampedCovariance>;

/// Ground truth as read from a file: poses, plus velocities when the format has them.
struct GroundTruth {
  Trajectory poses;                       ///< T_world_body; q = identity when !has_rotation
  bool has_rotation = true;               ///< false for position-only data (leica0)
  std::vector<Eigen::Vector3d> velocity;  ///< v_world [m/s], parallel to poses, or empty
  std::vector<Eigen::Vector3d> gyro_bias;  ///< b_ω [rad/s], parallel to poses, or empty
  std::vector<Eigen::Vector3d> acc_bias;   ///< b_a [m/s^2], parallel to poses, or empty
  std::string format;                     ///< "euroc-state", "euroc-vicon", "euroc-leica", "tum"
};

/// Parses a decimal time in seconds ("1403715273.262142976", "12.5", "1e3") to nanoseconds
/// exactly (digits beyond 1 ns are rounded). Returns false on a malformed or non-finite string,
/// and on a value beyond the int64 range (|t| > 9223372036.854775807 s), which then sets
/// *out_of_range when given. The TUM and covariance readers make an out-of-range stamp an
/// error naming file and line.
bool parseSecondsToNs(const std::string& text, Timestamp* t_ns, bool* out_of_range = nullptr);

/// Formats a time stamp [ns] as seconds with nine decimals, exactly ("12.000000005").
std::string formatNsAsSeconds(Timestamp t_ns);

/// Reads a TUM trajectory: one pose per line, `t x y z qx qy qz qw` separated by blanks
/// (commas are accepted too), t in seconds, `#` starts a comment line.
Result<Trajectory> readTumTrajectory(const std::string& path, ReadReport* report = nullptr);

/// Writes a TUM trajectory with exact nanosecond stamps and round-trip double precision.
Status writeTumTrajectory(const std::string& path, const Trajectory& trajectory,
                          const std::string& header_comment = "");

/// Writes a TUM trajectory one pose at a time (what writeTumTrajectory writes, streamed): a long
/// run's outputs go to disk as they are produced instead of accumulating in memory. Not
/// thread-safe; use one writer per thread.
/// Flushes and closes a streamed output file; an error names the file (and the system's reason
/// when the failure shows at this last flush: an earlier one leaves only the stream's state).
/// Every streamed writer of msvio closes through it.
Status closeOutputStream(std::ofstream& out, const std::string& path);

class TumTrajectoryWriter {
 public:
  /// Creates (truncates) `path` and writes the header lines.
  static Result<TumTrajectoryWriter> open(const std::string& path, const std::string& header_comment = "");
  void write(const StampedPose& pose);
  /// Hands the lines written so far to the operating system, so that the file on disk is a
  /// valid prefix (header and whole lines) should the process die; errors show at close().
  void flush() { out_.flush(); }
  /// Flushes and closes; an error names the file when any write failed.
  Status close();

 private:
  TumTrajectoryWriter(std::string path, std::ofstream out) : path_(std::move(path)), out_(std::move(out)) {}
  std::string path_;
  std::ofstream out_;
  std::string line_;  // reused: no allocation per pose once grown
};

/// One full estimator state for states.csv: pose, velocity and the IMU biases, with the 1σ of
/// each component from the latest-state covariance (NaN where none was computed).
struct StampedState {
  Timestamp t_ns = 0;
  Pose pose;                                             ///< T_world_body
  Eigen::Vector3d v = Eigen::Vector3d::Zero();           ///< body velocity in the world frame [m/s]
  Eigen::Vector3d b_w = Eigen::Vector3d::Zero();         ///< gyroscope bias [rad/s]
  Eigen::Vector3d b_a = Eigen::Vector3d::Zero();         ///< accelerometer bias [m/s^2]
  /// σ of [δp world (m), δθ body (rad), δv (m/s), δb_w (rad/s), δb_a (m/s^2)].
  Eigen::Matrix<double, 15, 1> sigma = Eigen::Matrix<double, 15, 1>::Constant(std::nan(""));
};

/// Writes states.csv one keyframe at a time: the first 17 columns are EuRoC's
/// state_groundtruth_estimate0 layout (t [ns], p, q wxyz, v, b_w, b_a), so the file reads as an
/// EuRoC ground truth (readEurocGroundTruth); 15 σ columns follow (docs/formats.md). Flushed like
/// TumTrajectoryWriter: the file on disk is always a valid prefix.
class StateWriter {
 public:
  static Result<StateWriter> open(const std::string& path);
  void write(const StampedState& s);
  void flush() { out_.flush(); }
  Status close();

 private:
  StateWriter(std::string path, std::ofstream out) : path_(std::move(path)), out_(std::move(out)) {}
  std::string path_;
  std::ofstream out_;
  std::string line_;
};

/// calibration.csv (`msvio run` while the calibration is estimated online, issue 12's full-state
/// output), written row by row: per keyframe, one row per camera — its extrinsic T_bc (body
/// frame), time offset (t_imu = t_cam + d), their σ (CameraCalibrationEstimate::sigma: δp in the
/// IMU frame, δθ about the camera's axes), the accelerometer scale correction s (B.3) with its
/// σ (zero when not estimated), then the IMU intrinsics L_a (6 entries, B.50), L_ω (9, B.51) in
/// use and their σ (zero where not estimated). Format: docs/formats.md.
class CalibrationWriter {
 public:
  static Result<CalibrationWriter> open(const std::string& path);
  void write(Timestamp t_ns, const std::string& camera, const CameraCalibrationEstimate& c,
             const Eigen::Vector3d& acc_scale, const Eigen::Vector3d& acc_scale_sigma,
             const ImuIntrinsicsEstimate& imu_intrinsics);
  void flush() { out_.flush(); }
  Status close();

 private:
  CalibrationWriter(std::string path, std::ofstream out) : path_(std::move(path)), out_(std::move(out)) {}
  std::string path_;
  std::ofstream out_;
  std::string line_;
};

/// One calibration.csv row (CalibrationWriter's format): a camera's online calibration at a
/// keyframe, as written — `estimate.T_ic` holds the body-frame T_bc, the σ are
/// CameraCalibrationEstimate::sigma's (NaN where the file has `nan`).
struct StampedCalibration {
  Timestamp t_ns = 0;
  std::string camera;
  CameraCalibrationEstimate estimate;
  Eigen::Vector3d acc_scale = Eigen::Vector3d::Zero();        ///< s of (I + diag(s)) L_a (B.3)
  Eigen::Vector3d acc_scale_sigma = Eigen::Vector3d::Zero();  ///< its σ (0: not estimated)
  /// The IMU intrinsics in use and their σ (0: not estimated); identity with σ 0 in a file of the
  /// 23-column format (written before the intrinsics columns), has_imu_intrinsics false.
  ImuIntrinsicsEstimate imu_intrinsics;
  bool has_imu_intrinsics = false;
};

/// Reads calibration.csv (CalibrationWriter's format, 53 columns; the former 23-column format,
/// without the IMU intrinsics, too). Rows with a wrong column
/// count, a bad number, a negative σ or a degenerate quaternion are skipped with a warning
/// "file:line: why"; a row whose stamp is not after the same camera's previous row is dropped.
/// Errors: missing or unreadable file, no valid row (both name the file).
Result<std::vector<StampedCalibration>> readCalibration(const std::string& path, ReadReport* report = nullptr);

/// Reads states.csv (StateWriter's format), σ columns included ("nan" = no covariance). Rows
/// with a wrong column count, a bad number or an unsorted stamp are skipped with a warning.
Result<std::vector<StampedState>> readStates(const std::string& path, ReadReport* report = nullptr);

/// Writes a covariance side file (the format of writeCovariance) one entry at a time.
class CovarianceWriter {
 public:
  static Result<CovarianceWriter> open(const std::string& path, const std::string& header_comment = "");
  void write(Timestamp t_ns, const Eigen::Matrix<double, 6, 6>& cov);
  void flush() { out_.flush(); }  ///< as TumTrajectoryWriter::flush()
  Status close();

 private:
  CovarianceWriter(std::string path, std::ofstream out) : path_(std::move(path)), out_(std::move(out)) {}
  std::string path_;
  std::ofstream out_;
  std::string line_;
};

/// Reads a covariance side file: per line `t c00 c01 c02 c03 c04 c05 c11 c12 ... c55`, i.e. the
/// time [s] followed by the 21 upper-triangle entries of the 6x6 covariance, row by row, in the
/// [δp, δθ] order of StampedCovariance. Non-symmetric-positive-semidefinite (negative
/// diagonal) rows are skipped with a warning.
Result<CovarianceSeries> readCovariance(const std::string& path, ReadReport* report = nullptr);

/// Writes a covariance side file in the format readCovariance() reads (upper triangle is used).
Status writeCovariance(const std::string& path, const CovarianceSeries& covariances,
                       const std::string& header_comment = "");

/// Reads an EuRoC / ASL ground-truth data.csv: state_groundtruth_estimate0 (17 columns:
/// t [ns], p, q_wxyz, v, b_w, b_a), vicon0 (8 columns: t, p, q_wxyz) or leica0 (4 columns:
/// t, p), or msvio's states.csv (those 17 columns, then 15 σ columns, which are not read). The
/// kind is taken from the header line, else from the first row's column count.
/// Note the quaternion is stored w first.
Result<GroundTruth> readEurocGroundTruth(const std::string& path, ReadReport* report = nullptr);

/// Reads ground truth of any supported kind, detected from the content: a directory (an
/// EuRoC dataset root, its mav0/, or a sensor folder) is searched for
/// state_groundtruth_estimate0, vicon0 then leica0 data.csv; a file whose first data line has
/// commas and an integer nanosecond stamp is EuRoC CSV; anything else is read as TUM.
Result<GroundTruth> readGroundTruth(const std::string& path, ReadReport* report = nullptr);

}  // namespace msvio::io
