// SlidingWindow: the online calibration's state — the cameras' extrinsics and time offsets
// (App. E) and the IMU intrinsics (App. B.3): values, starting points and σ. Their blocks and
// factors in the problem: sliding_window_solve.cpp.
#include <algorithm>
#include <cmath>

#include "msvio/backend/sliding_window.h"
#include "msvio/backend/window_solver.h"  // complete type for the members
#include "sliding_window_internal.h"

namespace msvio {

Pose SlidingWindow::extrinsic(int cam) const {
  if (!options_.calibration.estimate_extrinsics) return cameras_[static_cast<size_t>(cam)].T_bc;
  const double* x = calib_[static_cast<size_t>(cam)].T_ic;
  return Pose(Eigen::Quaterniond(x[6], x[3], x[4], x[5]), Eigen::Vector3d(x[0], x[1], x[2]));
}

CameraCalibrationEstimate SlidingWindow::calibration(int cam) const {
  const CalibrationState& st = calib_.at(static_cast<size_t>(cam));
  return {extrinsic(cam), st.time_offset_s[0], st.sigma};
}

void SlidingWindow::readCalibrationSigma(const Problem& p, const Eigen::MatrixXd& global_cov) {
  // The global blocks' tangents come first in the reduced state, in the description's block
  // order (toNative adds them in that order; reducedStateInformation uses it too).
  int offset = 0;
  for (const Problem::Block& b : p.blocks) {
    if (b.kind != Problem::BlockKind::kGlobal) continue;
    const int n = b.info.tangent_size;
    if (offset + n > global_cov.rows()) return;
    const Eigen::VectorXd sigma = global_cov.diagonal().segment(offset, n).cwiseMax(0.0).cwiseSqrt();
    for (CalibrationState& st : calib_) {
      if (b.address() == st.T_ic) st.sigma.head<6>() = sigma;
      if (b.address() == st.time_offset_s) st.sigma(6) = sigma(0);
    }
    if (b.address() == acc_scale_) acc_scale_sigma_ = sigma;
    if (b.address() == imu_intrinsics_) imu_intrinsics_sigma_ = sigma;
    offset += n;
  }
}

Status SlidingWindow::setCalibration(int cam, const CameraCalibrationEstimate& c) {
  if (cam < 0 || cam >= static_cast<int>(calib_.size()))
    return Status::Errorf("SlidingWindow::setCalibration: no camera {}", cam);
  if (!keyframes_.empty())
    return Status::Error("SlidingWindow::setCalibration: the window is already running");
  if (!c.T_ic.p.allFinite() || !c.T_ic.q.coeffs().allFinite() || !std::isfinite(c.time_offset_s))
    return Status::Errorf("SlidingWindow::setCalibration: camera {}: not finite", cam);
  CalibrationState& st = calib_[static_cast<size_t>(cam)];
  const Eigen::Quaterniond q = c.T_ic.q.normalized();
  const double v[7] = {c.T_ic.p.x(), c.T_ic.p.y(), c.T_ic.p.z(), q.x(), q.y(), q.z(), q.w()};
  std::copy(v, v + 7, st.T_ic);
  st.time_offset_s[0] = c.time_offset_s;
  st.prior_mean = {Pose(q, c.T_ic.p), c.time_offset_s};
  return Status::Ok();
}

Status SlidingWindow::setAccScale(const Eigen::Vector3d& s) {
  if (!keyframes_.empty()) return Status::Error("SlidingWindow::setAccScale: the window is already running");
  if (!s.allFinite()) return Status::Error("SlidingWindow::setAccScale: not finite");
  Eigen::Map<Eigen::Vector3d>{acc_scale_} = s;
  acc_scale_prior_mean_ = s;
  return Status::Ok();
}

ImuIntrinsicsEstimate SlidingWindow::imuIntrinsics() const {
  ImuIntrinsicsEstimate out{imu_options_.L_a, imu_options_.L_w, ImuIntrinsicsVector::Zero()};
  switch (options_.calibration.imu_intrinsics) {
    case ImuIntrinsicsEstimation::kNone:
      break;
    case ImuIntrinsicsEstimation::kAccScale: {
      // L_a' = (I + diag(s)) L_a: row r of L_a scaled by 1 + s_r, so σ(L_a,rc) = σ(s_r) |L_a,rc|.
      out.L_a = (Eigen::Vector3d::Ones() + accScale()).asDiagonal() * imu_options_.L_a;
      Eigen::Matrix3d sigma = acc_scale_sigma_.asDiagonal() * imu_options_.L_a.cwiseAbs();
      out.sigma.head<kAccIntrinsicsDim>() = accIntrinsicsVector(sigma);
      break;
    }
    case ImuIntrinsicsEstimation::kFull:
      fullIntrinsics(&out.L_a, &out.L_w);
      out.sigma = imu_intrinsics_sigma_;
      break;
  }
  return out;
}

void SlidingWindow::fullIntrinsics(Eigen::Matrix3d* L_a, Eigen::Matrix3d* L_w) const {
  applyIntrinsicsCorrection(imu_options_.L_a, imu_options_.L_w,
                            Eigen::Map<const ImuIntrinsicsVector>(imu_intrinsics_), L_a, L_w);
}

Status SlidingWindow::setImuIntrinsics(const ImuIntrinsicsEstimate& c) {
  if (!keyframes_.empty())
    return Status::Error("SlidingWindow::setImuIntrinsics: the window is already running");
  if (!c.L_a.allFinite() || !c.L_w.allFinite())
    return Status::Error("SlidingWindow::setImuIntrinsics: not finite");
  const ImuIntrinsicsVector x = intrinsicsCorrection(c.L_a, c.L_w, imu_options_.L_a, imu_options_.L_w);
  Eigen::Map<ImuIntrinsicsVector>{imu_intrinsics_} = x;
  imu_intrinsics_prior_mean_ = x;
  return Status::Ok();
}

}  // namespace msvio
