#include "msvio/eval/reference_gravity.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>
#include <Eigen/QR>

#include "msvio/eval/association.h"

namespace msvio::eval {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

/// One second difference: rows A (3×6, unknowns [g; b_a]) and right-hand side b.
struct WindowRows {
  Eigen::Matrix<double, 3, 6> A;
  Eigen::Vector3d b;
};

/// Builds the rows of the window [t0, t0 + 2T], or false when the ground truth or the IMU does not
/// cover it (a gap longer than max_imu_gap_s).
bool windowRows(const Trajectory& gt, const std::vector<ImuSample>& imu, Timestamp t0, double T,
                double max_imu_gap_s, std::size_t* gt_hint, WindowRows* out) {
  const Timestamp T_ns = static_cast<Timestamp>(std::llround(T * 1e9));
  const Timestamp tm = t0 + T_ns, t2 = t0 + 2 * T_ns;
  Pose p0, pm, p2;
  constexpr double kMaxGtGap = 0.25;  // [s] same default as the association (H.2)
  std::size_t h = *gt_hint;
  if (!interpolatePose(gt, t0, false, kMaxGtGap, &p0, &h)) return false;
  *gt_hint = h;
  if (!interpolatePose(gt, tm, false, kMaxGtGap, &pm, &h) || !interpolatePose(gt, t2, false, kMaxGtGap, &p2, &h)) {
    return false;
  }
  // Each sample is a point sample at t_i (EuRoC stamps the instant of the reading), so it stands
  // for the cell between the midpoints to its neighbours; a zero-order hold over [t_i, t_i+1)
  // would shift the force half a period late, which biases the second difference by δ·Δv.
  if (imu.front().t_ns > t0 || imu.back().t_ns < t2) return false;
  auto it = std::upper_bound(imu.begin(), imu.end(), t0, [](Timestamp t, const ImuSample& s) { return t < s.t_ns; });
  std::size_t i = static_cast<std::size_t>(it - imu.begin());
  if (i > 0) --i;  // the last sample at or before t0: its cell may reach past t0
  Eigen::Vector3d force = Eigen::Vector3d::Zero();  // Σ w R a_m Δt
  Eigen::Matrix3d rot = Eigen::Matrix3d::Zero();     // Σ w R Δt
  std::size_t rot_hint = *gt_hint;
  for (; i < imu.size(); ++i) {
    const Timestamp lo = i == 0 ? imu[i].t_ns : imu[i - 1].t_ns + (imu[i].t_ns - imu[i - 1].t_ns) / 2;
    if (lo >= t2) break;
    const Timestamp hi = i + 1 == imu.size() ? imu[i].t_ns : imu[i].t_ns + (imu[i + 1].t_ns - imu[i].t_ns) / 2;
    if (hi <= t0) continue;
    if (i + 1 < imu.size() && (imu[i + 1].t_ns - imu[i].t_ns) * 1e-9 > max_imu_gap_s) return false;
    if (i > 0 && (imu[i].t_ns - imu[i - 1].t_ns) * 1e-9 > max_imu_gap_s) return false;
    Pose body;
    if (!interpolatePose(gt, std::clamp(imu[i].t_ns, t0, t2), false, kMaxGtGap, &body, &rot_hint)) return false;
    const Eigen::Matrix3d R = body.R();
    // The tent is linear on each side of tm, so split the cell there: the midpoint rule is then
    // exact for w.
    const Timestamp a = std::max(lo, t0), e = std::min(hi, t2);
    const Timestamp cuts[3] = {a, std::clamp(tm, a, e), e};
    double weight = 0.0;  // ∫ w over the cell [s²]
    for (int c = 0; c < 2; ++c) {
      if (cuts[c + 1] <= cuts[c]) continue;
      const Timestamp mid = cuts[c] + (cuts[c + 1] - cuts[c]) / 2;
      weight += (T - std::abs((mid - tm) * 1e-9)) * ((cuts[c + 1] - cuts[c]) * 1e-9);
    }
    force += weight * (R * imu[i].acc);
    rot += weight * R;
  }
  // Δ²p = g T² + Σ w R (a_m − b_a) Δt  →  [T² I, −Σ w R Δt] [g; b_a] = Δ²p − Σ w R a_m Δt.
  out->A.leftCols<3>() = T * T * Eigen::Matrix3d::Identity();
  out->A.rightCols<3>() = -rot;
  out->b = (p2.p - 2.0 * pm.p + p0.p) - force;
  return true;
}

}  // namespace

Result<ReferenceGravity> estimateReferenceGravity(const Trajectory& gt, const std::vector<ImuSample>& imu,
                                                  const ReferenceGravityOptions& options) {
  if (Status s = validateOptions(options); !s.ok()) return s;
  if (gt.size() < 3) return Status::Errorf("reference gravity: the ground truth has {} poses", gt.size());
  if (imu.size() < 10) return Status::Errorf("reference gravity: the IMU has {} samples", imu.size());
  // A gap is a sample interval longer than 4 median periods.
  std::vector<double> periods;
  periods.reserve(imu.size());
  for (std::size_t i = 1; i < imu.size(); ++i) periods.push_back((imu[i].t_ns - imu[i - 1].t_ns) * 1e-9);
  std::nth_element(periods.begin(), periods.begin() + periods.size() / 2, periods.end());
  const double max_imu_gap = 4.0 * periods[periods.size() / 2];

  const Timestamp stride = static_cast<Timestamp>(std::llround(options.stride * 1e9));
  const Timestamp span = static_cast<Timestamp>(std::llround(2.0 * options.window * 1e9));
  const Timestamp first = std::max(gt.front().t_ns, imu.front().t_ns);
  const Timestamp last = std::min(gt.back().t_ns, imu.back().t_ns);
  std::vector<WindowRows> rows;
  std::size_t hint = 0;
  for (Timestamp t0 = first; t0 + span <= last; t0 += stride) {
    WindowRows r;
    if (windowRows(gt, imu, t0, options.window, max_imu_gap, &hint, &r)) rows.push_back(r);
  }
  if (rows.size() < 6) {
    return Status::Errorf(
        "reference gravity: {} windows of {} s where the ground truth and the IMU overlap without gaps; need 6",
        rows.size(), 2.0 * options.window);
  }
  Eigen::MatrixXd A(3 * rows.size(), 6);
  Eigen::VectorXd b(3 * rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    A.middleRows<3>(3 * k) = rows[k].A;
    b.segment<3>(3 * k) = rows[k].b;
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  if (qr.rank() < 6) {
    return Status::Error(
        "reference gravity: gravity and the accelerometer bias are not separable (the body never rotated)");
  }
  const Eigen::Matrix<double, 6, 1> x = qr.solve(b);
  if (!x.allFinite()) return Status::Error("reference gravity: non-finite fit");
  ReferenceGravity out;
  out.gravity = x.head<3>();
  out.acc_bias = x.tail<3>();
  out.windows = static_cast<int>(rows.size());
  const Eigen::VectorXd residual = b - A * x;
  out.residual_rms = std::sqrt(residual.squaredNorm() / residual.size());
  const double g = out.gravity.norm();
  if (!(g > 9.0 && g < 10.6)) {
    return Status::Errorf("reference gravity: fitted |g| = {:.3f} m/s² is implausible (ground truth not the IMU's frame?)", g);
  }
  if (out.acc_bias.norm() > options.max_acc_bias) {
    return Status::Errorf(
        "reference gravity: the fit needs an accelerometer bias of {:.2f} m/s² (> max_acc_bias {:.2f}): is the "
        "ground truth the IMU's pose, and the IMU the one recorded with it?",
        out.acc_bias.norm(), options.max_acc_bias);
  }
  const Eigen::Vector3d down = out.gravity / g;
  out.tilt_deg = std::acos(std::clamp(-down.z(), -1.0, 1.0)) * kRadToDeg;
  if (out.tilt_deg > options.max_tilt) {
    return Status::Errorf(
        "reference gravity: the ground truth's frame would be tilted {:.2f}° (> max_tilt {:.2f}°): is the ground "
        "truth the IMU's pose, and the IMU the one recorded with it?",
        out.tilt_deg, options.max_tilt);
  }
  // 1σ of the tilt: the fit's covariance of g projected onto the plane normal to g.
  const double dof = std::max<double>(1.0, static_cast<double>(residual.size()) - 6.0);
  const Eigen::Matrix<double, 6, 6> AtA = A.transpose() * A;
  const Eigen::Matrix3d cov_g = (residual.squaredNorm() / dof) * AtA.inverse().topLeftCorner<3, 3>();
  const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - down * down.transpose();
  out.tilt_sigma_deg = std::sqrt((P * cov_g * P).trace()) / g * kRadToDeg;
  out.R_level = Eigen::Quaterniond::FromTwoVectors(down, -Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return out;
}

void levelGroundTruth(const Eigen::Matrix3d& R_level, io::GroundTruth* gt) {
  const Eigen::Quaterniond q_level(R_level);
  for (StampedPose& s : gt->poses) {
    s.pose.p = R_level * s.pose.p;
    s.pose.q = (q_level * s.pose.q).normalized();
  }
  for (Eigen::Vector3d& v : gt->velocity) v = R_level * v;
}

}  // namespace msvio::eval
