// Planar-ground flow velocity of the downward camera (aux/flow_velocity.h, thesis 4.3.1).
#include "msvio/aux/flow_velocity.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <vector>

namespace msvio {
namespace {

struct Pair {
  Eigen::Vector3d xb;  // [x; 1] in frame k
  Eigen::Vector2d xp;  // de-rotated frame-k+1 point
  double s = 0.0;      // n_kᵀ x̄
};

/// Least squares for u on the pairs flagged in `use`; false when singular.
bool solveU(const std::vector<Pair>& pairs, const std::vector<char>& use, Eigen::Vector3d& u,
            Eigen::Matrix3d& AtA) {
  AtA.setZero();
  Eigen::Vector3d Atb = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < pairs.size(); ++i) {
    if (!use[i]) continue;
    const Pair& p = pairs[i];
    const Eigen::RowVector3d a0(p.s, 0.0, -p.xp.x() * p.s);
    const Eigen::RowVector3d a1(0.0, p.s, -p.xp.y() * p.s);
    AtA += a0.transpose() * a0 + a1.transpose() * a1;
    Atb += a0.transpose() * (p.xp.x() - p.xb.x()) + a1.transpose() * (p.xp.y() - p.xb.y());
  }
  Eigen::LDLT<Eigen::Matrix3d> ldlt(AtA);
  if (ldlt.info() != Eigen::Success || ldlt.rcond() < 1e-12) return false;
  u = ldlt.solve(Atb);
  return true;
}

/// Normalized-plane distance between x' and its prediction π(x̄ + s u).
double residual(const Pair& p, const Eigen::Vector3d& u) {
  const Eigen::Vector3d y = p.xb + p.s * u;
  if (y.z() <= 1e-9) return 1e9;
  return (y.head<2>() / y.z() - p.xp).norm();
}

}  // namespace

Eigen::Vector2d levelVelocityFromFlow(const Eigen::Vector3d& u, double d, const FlowGeometry& g,
                                      Eigen::Matrix<double, 2, 4>* J) {
  const Eigen::Matrix3d Rl = Eigen::AngleAxisd(g.pitch, Eigen::Vector3d::UnitY()).toRotationMatrix() *
                             Eigen::AngleAxisd(g.roll, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Matrix<double, 2, 3> M = (Rl * g.T_ic.R()).topRows<2>();
  const Eigen::Vector3d v_c = -u * d / g.dt_s;                                   // (4.32)
  const Eigen::Vector3d v_i = g.T_ic.R() * v_c - g.omega_i.cross(g.T_ic.p);     // (4.33)
  if (J) {
    J->leftCols<3>() = -(d / g.dt_s) * M;
    J->col(3) = -(M * u) / g.dt_s;
  }
  return (Rl * v_i).head<2>();                                                   // (4.34)
}

FlowVelocityResult flowVelocity(const FeatureFrame& f0, const FeatureFrame& f1, const FlowGeometry& g,
                                const FlowVelocityOptions& options) {
  FlowVelocityResult out;
  if (g.depth_m < options.min_depth_m || !(g.dt_s > 0.0)) {
    out.rejected = "too low";
    return out;
  }
  // Tracks in both frames (both sorted by id).
  std::vector<Pair> pairs;
  const Eigen::Matrix3d Rt = g.R_c1c0.transpose();
  size_t j = 0;
  for (const FeatureObservation& a : f0.features) {
    while (j < f1.features.size() && f1.features[j].id < a.id) ++j;
    if (j == f1.features.size()) break;
    if (f1.features[j].id != a.id) continue;
    Pair p;
    p.xb = Eigen::Vector3d(a.xn.x(), a.xn.y(), 1.0);
    const Eigen::Vector3d w = Rt * Eigen::Vector3d(f1.features[j].xn.x(), f1.features[j].xn.y(), 1.0);
    if (w.z() <= 1e-6) continue;
    p.xp = w.head<2>() / w.z();
    p.s = g.n_c0.dot(p.xb);
    if (p.s <= 1e-6) continue;  // a ray that does not meet the ground
    pairs.push_back(p);
  }
  out.shared = static_cast<int>(pairs.size());
  if (out.shared < options.min_features) {
    out.rejected = "too few features";
    return out;
  }
  std::vector<char> use(pairs.size(), 1);
  Eigen::Vector3d u;
  Eigen::Matrix3d AtA;
  int inliers = out.shared;
  for (int round = 0; round < 3; ++round) {
    if (!solveU(pairs, use, u, AtA)) {
      out.rejected = "too few features";
      return out;
    }
    if (round == 2) break;
    inliers = 0;
    for (size_t i = 0; i < pairs.size(); ++i) {
      use[i] = residual(pairs[i], u) < options.inlier_threshold;
      inliers += use[i];
    }
    if (inliers < options.min_features) break;
  }
  out.inliers = inliers;
  if (inliers < options.min_features) {
    out.rejected = "too few features";
    return out;
  }
  if (inliers < options.min_inlier_fraction * out.shared) {
    out.rejected = "ground not planar";
    return out;
  }
  double ss = 0.0;
  for (size_t i = 0; i < pairs.size(); ++i) {
    if (use[i]) ss += std::pow(residual(pairs[i], u), 2);
  }
  FlowVelocity fv;
  fv.u = u;
  fv.shared = out.shared;
  fv.inliers = inliers;
  fv.rms = std::sqrt(ss / inliers);
  const double sigma2 = std::max(options.pixel_sigma * options.pixel_sigma, ss / std::max(1, 2 * inliers - 3));
  Eigen::Matrix4d C = Eigen::Matrix4d::Zero();
  C.topLeftCorner<3, 3>() = sigma2 * AtA.inverse();
  C(3, 3) = g.depth_var;
  Eigen::Matrix<double, 2, 4> J;
  fv.v_l = levelVelocityFromFlow(u, g.depth_m, g, &J);
  fv.cov = J * C * J.transpose();
  out.velocity = fv;
  return out;
}

}  // namespace msvio
