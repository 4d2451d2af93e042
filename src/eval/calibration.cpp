#include "msvio/eval/calibration.h"

#include <fmt/format.h>

#include "diagonal_errors.h"
#include "msvio/core/so3.h"
#include "msvio/core/time.h"

namespace msvio::eval {
namespace {

/// Per-keyframe errors of one camera's rows (the file comment of calibration.h).
void appendErrors(const io::StampedCalibration& row, const CalibrationTruth& truth, const Eigen::Matrix3d& R_bi,
                  CameraCalibrationComparison& out) {
  const CameraCalibrationEstimate& est = row.estimate;
  const Eigen::Quaterniond q_est = est.T_ic.q.normalized(), q_true = truth.T_bc.q.normalized();
  out.translation.error.push_back(R_bi.transpose() * (est.T_ic.p - truth.T_bc.p));
  out.rotation.error.push_back(logQuat(q_true.conjugate() * q_est));  // q_est = q_true ⊗ Exp(e_θ)
  out.time_offset.error.push_back(Eigen::Vector3d(est.time_offset_s - truth.time_offset_s, 0, 0));
  out.translation.sigma.push_back(est.sigma.segment<3>(0));
  out.rotation.sigma.push_back(est.sigma.segment<3>(3));
  out.time_offset.sigma.push_back(Eigen::Vector3d(est.sigma(6), 0, 0));
}

/// RMSE, final values and the NEES summary of a block whose errors and σ are filled.
void finishBlock(CalibrationBlock& b, int dof, double confidence) {
  b.dof = dof;
  std::vector<double> nees(b.error.size());
  for (std::size_t i = 0; i < b.error.size(); ++i) nees[i] = diagonalNees(b.error[i], b.sigma[i], dof);
  b.nees = summarizeNees(std::move(nees), dof, confidence);
  b.rmse = rmsePerAxis(b.error);
  b.final_error = b.error.back();
  b.final_sigma = b.sigma.back();
  for (int k = 0; k < dof; ++k) {
    const double s = b.final_sigma(k);
    if (std::isfinite(s) && s > 0) b.final_normalized(k) = b.final_error(k) / s;
  }
}

}  // namespace

Result<CameraCalibrationComparison> compareCameraCalibration(const std::vector<io::StampedCalibration>& rows,
                                                             const CalibrationTruth& truth,
                                                             const Eigen::Matrix3d& R_bi, double confidence) {
  CameraCalibrationComparison out;
  out.truth = truth;
  for (const io::StampedCalibration& row : rows) {
    if (row.camera != truth.camera) continue;
    out.t.push_back(toSec(row.t_ns - rows.front().t_ns));
    appendErrors(row, truth, R_bi, out);
  }
  if (out.t.empty()) return Status::Errorf("calibration: no row of camera '{}'", truth.camera);
  finishBlock(out.translation, 3, confidence);
  finishBlock(out.rotation, 3, confidence);
  finishBlock(out.time_offset, 1, confidence);
  return out;
}

}  // namespace msvio::eval
