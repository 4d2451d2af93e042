#pragma once
/// @file Recorded IMU streams for `msvio sim` (scenario key `imu: {recorded: FILE}`).
///
/// Instead of simulating the IMU from the trajectory, the samples of a real recording are copied
/// into mav0/imu0: with a recorded trajectory (trajectory type `recorded`) this renders images for
/// a real flight next to its real IMU data. The file is an EuRoC/ASL imu0/data.csv: one sample per
/// line "t [ns], w_x, w_y, w_z [rad/s], a_x, a_y, a_z [m/s^2]", lines starting with '#' are
/// comments. Clock: trajectory time τ = t − t_ref, where t_ref is the first stamp of the recorded
/// trajectory file (or of the IMU file when the trajectory is not recorded); samples with
/// τ ∈ [0, duration] are kept and written with the stamp time_origin_ns + τ (set time_origin_ns
/// to t_ref to keep the original stamps).

#include <string>
#include <vector>

#include <Eigen/Core>

#include "msvio/core/measurements.h"
#include "msvio/core/status.h"
#include "msvio/core/time.h"

namespace msvio::sim {

/// Reads an EuRoC/ASL IMU CSV. Errors name "file:line" for a row with a wrong column count, a
/// field that is not a number, or a stamp not later than the previous one; an empty file or a
/// missing file is an error too.
Result<std::vector<ImuSample>> readImuCsv(const std::string& path);

/// The samples of `all` with τ = t − t_ref_ns in [0, duration_ns], stamps replaced by τ [ns].
/// Fails (naming `path`) unless they cover the span: the first kept sample within 1.5 sample
/// periods of τ = 0, the last within 1.5 periods of the end, and no gap longer than 10 periods
/// (period = median spacing of `all`). `rate_hz` (optional) receives 1 / median spacing,
/// rounded to 0.01 Hz.
Result<std::vector<ImuSample>> recordedImuWindow(const std::vector<ImuSample>& all, Timestamp t_ref_ns,
                                                 Timestamp duration_ns, const std::string& path,
                                                 double* rate_hz = nullptr);

/// Gyroscope and accelerometer biases of an EuRoC state_groundtruth_estimate0 data.csv (columns
/// 12-17), linearly interpolated at `t_ns` (clamped at the ends). Empty when the file is not an
/// EuRoC state file (then the ground truth gets zero biases).
struct RecordedBiases {
  std::vector<Timestamp> t_ns;
  std::vector<Eigen::Vector3d> gyro, acc;
  bool empty() const { return t_ns.empty(); }
  void at(Timestamp t, Eigen::Vector3d* b_g, Eigen::Vector3d* b_a) const;
};
RecordedBiases readEurocStateBiases(const std::string& path);

}  // namespace msvio::sim
