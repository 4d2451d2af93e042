#include "msvio/eval/consistency.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>

#include "msvio/core/so3.h"
#include "msvio/eval/statistics.h"

namespace msvio::eval {
namespace {
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

/// e^T Σ^-1 e through an LDLT solve; NaN when Σ is not positive definite.
template <int N>
double mahalanobisSq(const Eigen::Matrix<double, N, 1>& e, const Eigen::Matrix<double, N, N>& S) {
  const Eigen::LDLT<Eigen::Matrix<double, N, N>> ldlt(S);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || (ldlt.vectorD().array() <= 0.0).any()) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  return e.dot(ldlt.solve(e));
}
}  // namespace

Eigen::Vector3d eulerZyx(const Eigen::Matrix3d& R) {
  return Eigen::Vector3d(std::atan2(R(2, 1), R(2, 2)), std::asin(std::clamp(-R(2, 0), -1.0, 1.0)),
                         std::atan2(R(1, 0), R(0, 0)));
}

Eigen::Matrix3d eulerZyxJacobian(const Eigen::Matrix3d& R) {
  // Euler rates from body rates: [φ̇ θ̇ ψ̇]^T = W(φ, θ) ω_b, and R Exp(δθ) moves along ω_b = δθ.
  const Eigen::Vector3d e = eulerZyx(R);
  const double sr = std::sin(e(0)), cr = std::cos(e(0));
  const double cp = std::cos(e(1)), tp = std::tan(e(1));
  Eigen::Matrix3d W;
  W << 1.0, sr * tp, cr * tp,  //
      0.0, cr, -sr,            //
      0.0, sr / cp, cr / cp;
  return W;
}

Eigen::Matrix3d headingTiltBasis(const Eigen::Matrix3d& R_wb) {
  // Row 0: u = R_wbᵀ e_z, the world vertical in the body frame — a body-frame error δθ = ψ u is a
  // pure heading change, R_wb Exp(ψ u) = Rz(ψ) R_wb. Rows 1-2: unit vectors completing u to an
  // orthonormal basis (the tilt NEES does not depend on which).
  const Eigen::Vector3d u = R_wb.transpose() * Eigen::Vector3d::UnitZ();
  Eigen::Vector3d a = u.cross(Eigen::Vector3d::UnitX());
  if (a.norm() < 0.5) a = u.cross(Eigen::Vector3d::UnitY());
  a.normalize();
  Eigen::Matrix3d B;
  B.row(0) = u.transpose();
  B.row(1) = a.transpose();
  B.row(2) = u.cross(a).transpose();
  return B;
}

Mat6 alignCovariance(const Mat6& cov, const Alignment& alignment) {
  Mat6 J = Mat6::Identity();
  J.topLeftCorner<3, 3>() = alignment.scale * alignment.R;
  return J * cov * J.transpose();
}

NeesResult summarizeNees(std::vector<double> values, int dof, double confidence) {
  NeesResult r;
  r.dof = dof;
  r.bound = chiSquareQuantile(confidence, dof);
  // Poses with a singular covariance (NaN) stay in `values` for plotting but carry no statistics.
  std::vector<double> finite;
  finite.reserve(values.size());
  for (double v : values) {
    if (std::isfinite(v)) finite.push_back(v);
  }
  r.values = std::move(values);
  r.count = finite.size();
  if (finite.empty()) return r;
  const ErrorStats st = computeStats(finite);
  r.mean = st.mean;
  r.median = st.median;
  std::size_t inside = 0;
  for (double v : finite) inside += v <= r.bound ? 1 : 0;
  const double n = static_cast<double>(finite.size());
  r.fraction_inside = static_cast<double>(inside) / n;
  const double alpha = 1.0 - confidence;
  r.mean_lower = chiSquareQuantile(0.5 * alpha, dof * n) / n;
  r.mean_upper = chiSquareQuantile(1.0 - 0.5 * alpha, dof * n) / n;
  r.effective_count = effectiveSampleSize(finite);
  const double ne = r.effective_count;
  r.mean_lower_effective = chiSquareQuantile(0.5 * alpha, dof * ne) / ne;
  r.mean_upper_effective = chiSquareQuantile(1.0 - 0.5 * alpha, dof * ne) / ne;
  return r;
}

Result<ConsistencyResult> computeConsistency(const Association& assoc, const Trajectory& aligned,
                                             const std::vector<Timestamp>& est_stamps,
                                             const io::CovarianceSeries& covariances, const Alignment& alignment,
                                             const ConsistencyOptions& options) {
  if (Status s = validateOptions(options); !s.ok()) return s;
  if (aligned.size() != assoc.gt.size()) return Status::Error("consistency: aligned estimate and association differ");
  const Timestamp tol = fromSec(options.stamp_tolerance);
  ConsistencyResult r;
  std::vector<double> np, nr, ny, nt, n6;
  for (std::size_t i = 0; i < assoc.gt.size(); ++i) {
    const Timestamp t = est_stamps.at(assoc.est_index[i]);
    auto it = std::lower_bound(covariances.begin(), covariances.end(), t - tol,
                               [](const io::StampedCovariance& c, Timestamp x) { return c.t_ns < x; });
    if (it == covariances.end() || it->t_ns > t + tol) {
      ++r.unmatched;
      continue;
    }
    const Mat6 S = alignCovariance(it->cov, alignment);
    const Pose& al = aligned[i].pose;
    const Pose& gt = assoc.gt[i].pose;
    r.pose_index.push_back(i);
    r.sigma_position.push_back(S.topLeftCorner<3, 3>().diagonal().cwiseMax(0.0).cwiseSqrt());
    const Eigen::Vector3d e_p = gt.p - al.p;
    np.push_back(mahalanobisSq<3>(e_p, S.topLeftCorner<3, 3>()));
    const Eigen::Matrix3d W = eulerZyxJacobian(al.R());
    const Eigen::Matrix3d S_rr = S.bottomRightCorner<3, 3>();
    r.sigma_euler.push_back((W * S_rr * W.transpose()).diagonal().cwiseMax(0.0).cwiseSqrt());
    if (assoc.gt_has_rotation) {
      const Eigen::Vector3d e_r = logQuat(Eigen::Quaterniond(al.q.conjugate() * gt.q));
      nr.push_back(mahalanobisSq<3>(e_r, S_rr));
      // Yaw and tilt split the rotation error about gravity (headingTiltBasis): the heading about
      // the world vertical is unobservable, the tilt is what gravity makes observable — for any
      // IMU mounting (ZYX Euler angles are near their singularity for EuRoC's x-up IMU).
      const Eigen::Matrix3d B = headingTiltBasis(al.R());
      const Eigen::Vector3d e_b = B * e_r;
      const Eigen::Matrix3d S_b = B * S_rr * B.transpose();
      ny.push_back(S_b(0, 0) > 0.0 ? e_b(0) * e_b(0) / S_b(0, 0) : std::numeric_limits<double>::quiet_NaN());
      nt.push_back(mahalanobisSq<2>(Eigen::Vector2d(e_b.tail<2>()), Eigen::Matrix2d(S_b.bottomRightCorner<2, 2>())));
      Vec6 e6;
      e6 << e_p, e_r;
      n6.push_back(mahalanobisSq<6>(e6, S));
    }
  }
  r.matched = r.pose_index.size();
  if (r.matched == 0) {
    return Status::Errorf("consistency: no covariance stamp matches an associated estimate pose (tolerance {} s)",
                          options.stamp_tolerance);
  }
  r.position = summarizeNees(np, 3, options.confidence);
  if (assoc.gt_has_rotation) {
    r.rotation = summarizeNees(nr, 3, options.confidence);
    r.yaw = summarizeNees(ny, 1, options.confidence);
    r.tilt = summarizeNees(nt, 2, options.confidence);
    r.pose = summarizeNees(n6, 6, options.confidence);
  }
  return r;
}

}  // namespace msvio::eval
