#include "msvio/eval/alignment.h"

#include <cmath>

#include <Eigen/Geometry>

#include "msvio/core/so3.h"

namespace msvio::eval {

std::vector<std::size_t> selectAlignmentSubset(const std::vector<Timestamp>& t_ns, const AlignmentOptions& options) {
  std::vector<std::size_t> idx;
  const std::size_t n = t_ns.size();
  if (n == 0) return idx;
  if (options.subset == "first") {
    const Timestamp end = t_ns.front() + fromSec(options.first_duration);
    for (std::size_t i = 0; i < n && t_ns[i] <= end; ++i) idx.push_back(i);
  } else if (options.subset == "even") {
    const auto k = static_cast<std::size_t>(std::max(2, options.even_count));
    if (k >= n) {
      for (std::size_t i = 0; i < n; ++i) idx.push_back(i);
    } else {
      // Evenly spaced in index; the first and the last pair are always included.
      for (std::size_t j = 0; j < k; ++j) {
        idx.push_back(static_cast<std::size_t>(std::llround(static_cast<double>(j) * static_cast<double>(n - 1) /
                                                            static_cast<double>(k - 1))));
      }
    }
  } else {
    for (std::size_t i = 0; i < n; ++i) idx.push_back(i);
  }
  return idx;
}

Alignment align4DofInitial(const Pose& est0, const Pose& gt0) {
  Alignment a;
  a.method = "4dof-initial";
  // (H.4) Δψ = ψ_gt − ψ_est for a level body; in general the turn about the world vertical that
  // best takes the estimate's attitude onto the truth's (headingOf). ZYX yaw differences mix a
  // tilt error into Δψ when the body is far from level (EuRoC's x-up IMU: 1.1-1.6° on the hybrid
  // flight).
  const Pose T = fourDofChange(gt0, est0);
  a.R = T.R();                                         // (H.5)
  a.yaw = std::atan2(a.R(1, 0), a.R(0, 0));
  a.t = T.p;                                           // (H.6)
  a.num_used = 1;
  return a;
}

Result<Alignment> align4DofPositions(const std::vector<Eigen::Vector3d>& p_est, const std::vector<Eigen::Vector3d>& p_gt) {
  if (p_est.size() != p_gt.size()) return Status::Error("4-DOF alignment: position lists differ in length");
  if (p_est.size() < 2) return Status::Errorf("4-DOF alignment needs at least 2 positions, got {}", p_est.size());
  const double n = static_cast<double>(p_est.size());
  Eigen::Vector3d mean_est = Eigen::Vector3d::Zero();
  Eigen::Vector3d mean_gt = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < p_est.size(); ++i) {
    mean_est += p_est[i];
    mean_gt += p_gt[i];
  }
  mean_est /= n;  // (H.10)
  mean_gt /= n;   // (H.11)
  Eigen::Matrix3d P = Eigen::Matrix3d::Zero();  // (H.9), 0-based: P(0,1) is p12
  for (std::size_t i = 0; i < p_est.size(); ++i) P += (p_est[i] - mean_est) * (p_gt[i] - mean_gt).transpose();
  P /= n;
  const double s = P(0, 1) - P(1, 0);
  const double c = P(0, 0) + P(1, 1);
  if (std::hypot(s, c) < 1e-15) {
    return Status::Error("4-DOF alignment: horizontal positions are degenerate (all equal), yaw is unobservable");
  }
  Alignment a;
  a.method = "4dof";
  a.yaw = std::atan2(s, c);        // (H.8), corrected sign (see header)
  a.R = rotZ(a.yaw);
  a.t = mean_gt - a.R * mean_est;  // (H.12)
  a.num_used = p_est.size();
  return a;
}

Result<Alignment> alignUmeyama(const std::vector<Eigen::Vector3d>& p_est, const std::vector<Eigen::Vector3d>& p_gt,
                               bool with_scale) {
  if (p_est.size() != p_gt.size()) return Status::Error("Umeyama alignment: position lists differ in length");
  if (p_est.size() < 3) return Status::Errorf("Umeyama alignment needs at least 3 positions, got {}", p_est.size());
  Eigen::Matrix3Xd src(3, static_cast<Eigen::Index>(p_est.size()));
  Eigen::Matrix3Xd dst(3, static_cast<Eigen::Index>(p_gt.size()));
  for (std::size_t i = 0; i < p_est.size(); ++i) {
    src.col(static_cast<Eigen::Index>(i)) = p_est[i];
    dst.col(static_cast<Eigen::Index>(i)) = p_gt[i];
  }
  // Degenerate (collinear) point sets leave a rotation about the line undetermined.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : p_est) mean += p;
  mean /= static_cast<double>(p_est.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const auto& p : p_est) C.noalias() += (p - mean) * (p - mean).transpose();
  const Eigen::Vector3d sv = Eigen::JacobiSVD<Eigen::Matrix3d>(C).singularValues();
  if (sv(0) <= 0.0 || sv(1) < 1e-12 * sv(0)) {
    return Status::Error("Umeyama alignment: the estimate positions are collinear or identical");
  }
  const Eigen::Matrix4d T = Eigen::umeyama(src, dst, with_scale);
  Alignment a;
  a.method = with_scale ? "sim3" : "se3";
  const Eigen::Matrix3d sR = T.topLeftCorner<3, 3>();
  a.scale = with_scale ? std::cbrt(sR.determinant()) : 1.0;
  a.R = sR / a.scale;
  a.t = T.topRightCorner<3, 1>();
  a.yaw = yawOf(a.R);
  a.num_used = p_est.size();
  return a;
}

Result<Alignment> computeAlignment(const Trajectory& est, const Trajectory& gt, bool gt_has_rotation,
                                   const AlignmentOptions& options) {
  if (Status s = validateOptions(options); !s.ok()) return s;
  if (est.size() != gt.size() || est.empty()) return Status::Error("alignment: need equally many, >= 1, pose pairs");
  if (options.method == "none") {
    Alignment a;
    a.method = "none";
    return a;
  }
  if (options.method == "4dof-initial") {
    if (!gt_has_rotation) {
      return Status::Error("alignment 4dof-initial needs ground-truth orientation (H.3.1); this ground truth is "
                           "position-only, use 4dof, se3 or sim3");
    }
    return align4DofInitial(est.front().pose, gt.front().pose);
  }
  std::vector<Timestamp> t(est.size());
  for (std::size_t i = 0; i < est.size(); ++i) t[i] = est[i].t_ns;
  const std::vector<std::size_t> idx = selectAlignmentSubset(t, options);
  std::vector<Eigen::Vector3d> pe, pg;
  pe.reserve(idx.size());
  pg.reserve(idx.size());
  for (std::size_t i : idx) {
    pe.push_back(est[i].pose.p);
    pg.push_back(gt[i].pose.p);
  }
  if (options.method == "4dof") return align4DofPositions(pe, pg);
  return alignUmeyama(pe, pg, options.method == "sim3");
}

}  // namespace msvio::eval
