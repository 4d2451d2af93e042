// 3D velocity from depth-aided 3D-2D correspondences (aux/depth_velocity.h, thesis 7.3, 7.5).
#include "msvio/aux/depth_velocity.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "msvio/core/so3.h"

namespace msvio {
namespace {

/// A symmetric positive semi-definite 3 × 3 whose smallest eigenvalue is below 1e-10 of its largest
/// (LDLT's rcond estimate does not see every rank-2 case).
bool nearlySingular(const Eigen::Matrix3d& N) {
  const Eigen::Vector3d ev = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(N, Eigen::EigenvaluesOnly).eigenvalues();
  return !(ev(0) > 1e-10 * ev(2));
}

Eigen::Matrix<double, 2, 3> rowsA(const Eigen::Vector2d& x1) {
  Eigen::Matrix<double, 2, 3> A;
  A << 1.0, 0.0, -x1.x(), 0.0, 1.0, -x1.y();  // [e1ᵀ − x e3ᵀ; e2ᵀ − y e3ᵀ] (7.10)
  return A;
}

/// Reprojection error at frame k of correspondence c under (R, p) [normalized plane].
double reprojection(const DepthCorrespondence& c, const Eigen::Matrix3d& R, const Eigen::Vector3d& p) {
  const Eigen::Vector3d y = R * (c.d0 * c.h0) + p;
  if (y.z() <= 1e-6) return 1e9;
  return (y.head<2>() / y.z() - c.x1).norm();
}

/// Weighted solve of p on the flagged correspondences; z_i (frame-k depths) from p_lin.
/// N receives Σ AᵀWA, chi2 Σ rᵀWr at the solution (with these weights). False when singular.
bool weightedSolve(const std::vector<DepthCorrespondence>& cs, const std::vector<char>& use, const Eigen::Matrix3d& R,
                   const Eigen::Vector3d& p_lin, const DepthVelocityOptions& o, Eigen::Vector3d& p,
                   Eigen::Matrix3d& N, double* chi2, std::vector<Eigen::Matrix2d>* weights) {
  N.setZero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  if (weights) weights->assign(cs.size(), Eigen::Matrix2d::Zero());
  std::vector<Eigen::Matrix2d> W(cs.size());
  for (size_t i = 0; i < cs.size(); ++i) {
    if (!use[i]) continue;
    const DepthCorrespondence& c = cs[i];
    const Eigen::Matrix<double, 2, 3> A = rowsA(c.x1);
    const Eigen::Vector3d RP = R * (c.d0 * c.h0);
    const double z = std::max(1e-3, (RP + p_lin).z());
    const Eigen::Vector2d bd = A * (R * c.h0);  // ∂r/∂d0
    const double sd = std::max(o.depth_sigma_floor_m, o.depth_noise_coeff * c.d0 * c.d0);
    const Eigen::Matrix2d S =
        o.pixel_sigma * o.pixel_sigma * z * z * Eigen::Matrix2d::Identity() + sd * sd * bd * bd.transpose();
    W[i] = S.inverse();
    N += A.transpose() * W[i] * A;
    b -= A.transpose() * W[i] * (A * RP);
  }
  if (nearlySingular(N)) return false;
  p = N.ldlt().solve(b);
  if (chi2) {
    *chi2 = 0.0;
    for (size_t i = 0; i < cs.size(); ++i) {
      if (!use[i]) continue;
      const Eigen::Vector2d r = depthResidual(cs[i], R, p);
      *chi2 += r.dot(W[i] * r);
    }
  }
  if (weights) *weights = std::move(W);
  return true;
}

/// The unweighted solve from two correspondences (four equations, three unknowns).
bool pairSolve(const DepthCorrespondence& a, const DepthCorrespondence& b, const Eigen::Matrix3d& R,
               Eigen::Vector3d& p) {
  Eigen::Matrix<double, 4, 3> M;
  Eigen::Vector4d rhs;
  const Eigen::Matrix<double, 2, 3> Aa = rowsA(a.x1), Ab = rowsA(b.x1);
  M << Aa, Ab;
  rhs << -Aa * (R * (a.d0 * a.h0)), -Ab * (R * (b.d0 * b.h0));
  const Eigen::Matrix3d MtM = M.transpose() * M;
  if (nearlySingular(MtM)) return false;
  p = MtM.ldlt().solve(M.transpose() * rhs);
  return true;
}

}  // namespace

Eigen::Vector2d depthResidual(const DepthCorrespondence& c, const Eigen::Matrix3d& R, const Eigen::Vector3d& p,
                              Eigen::Matrix<double, 2, 3>* J_p, Eigen::Matrix<double, 2, 3>* J_theta) {
  const Eigen::Matrix<double, 2, 3> A = rowsA(c.x1);
  if (J_p) *J_p = A;                                           // (7.10)
  if (J_theta) *J_theta = -c.d0 * A * R * skew(c.h0);          // (7.14)
  return A * (R * (c.d0 * c.h0) + p);                          // (7.9)
}

std::optional<DepthVelocity> solveDepthTranslation(const std::vector<DepthCorrespondence>& cs, const Eigen::Matrix3d& R,
                                                   const DepthVelocityOptions& o, std::string* rejected,
                                                   std::vector<char>* inlier_mask) {
  auto reject = [&](const char* why) {
    if (rejected) *rejected = why;
    return std::optional<DepthVelocity>();
  };
  const size_t n = cs.size();
  if (static_cast<int>(n) < std::max(o.min_features, 2)) return reject("too few features");
  // RANSAC over pairs, with a fixed-seed generator: the same input gives the same result.
  uint64_t state = 0x9E3779B97F4A7C15ULL ^ static_cast<uint64_t>(n);
  auto next = [&state, n]() {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<size_t>((state >> 33) % n);
  };
  int best = -1;
  double best_err = 0.0;
  Eigen::Vector3d p_best = Eigen::Vector3d::Zero();
  for (int it = 0; it < o.ransac_iterations; ++it) {
    const size_t i = next();
    size_t j = next();
    if (j == i) j = (i + 1) % n;
    Eigen::Vector3d p;
    if (!pairSolve(cs[i], cs[j], R, p)) continue;
    int count = 0;
    double err = 0.0;
    for (const auto& c : cs) {
      const double e = reprojection(c, R, p);
      if (e < o.inlier_threshold) {
        ++count;
        err += e;
      }
    }
    if (count > best || (count == best && err < best_err)) {
      best = count;
      best_err = err;
      p_best = p;
    }
  }
  if (best < 2) return reject("too few inliers");
  std::vector<char> use(n, 0);
  Eigen::Vector3d p = p_best;
  Eigen::Matrix3d N;
  double chi2 = 0.0;
  int inliers = 0;
  std::vector<Eigen::Matrix2d> W;
  for (int round = 0; round < 3; ++round) {
    inliers = 0;
    for (size_t i = 0; i < n; ++i) {
      use[i] = reprojection(cs[i], R, p) < o.inlier_threshold;
      inliers += use[i];
    }
    if (inliers < std::max(o.min_features, 2)) return reject("too few inliers");
    if (!weightedSolve(cs, use, R, p, o, p, N, &chi2, &W)) return reject("too few features");
  }
  if (inliers < o.min_inlier_fraction * static_cast<double>(n)) return reject("too few inliers");
  DepthVelocity out;
  out.p = p;
  out.correspondences = static_cast<int>(n);
  out.inliers = inliers;
  double ss = 0.0;
  Eigen::Matrix3d B = Eigen::Matrix3d::Zero();  // Σ AᵀW ∂r/∂θ
  for (size_t i = 0; i < n; ++i) {
    if (!use[i]) continue;
    ss += std::pow(reprojection(cs[i], R, p), 2);
    Eigen::Matrix<double, 2, 3> A, Jt;
    depthResidual(cs[i], R, p, &A, &Jt);
    B += A.transpose() * W[i] * Jt;
  }
  out.rms = std::sqrt(ss / inliers);
  const Eigen::Matrix3d Ninv = N.inverse();
  const double dof = std::max(1, 2 * inliers - 3);
  const double s2 = std::max(1.0, chi2 / dof);
  const Eigen::Matrix3d Jpt = -Ninv * B;  // ∂p/∂θ at fixed weights
  out.cov_p = s2 * Ninv + o.rotation_sigma_rad * o.rotation_sigma_rad * Jpt * Jpt.transpose();
  if (inlier_mask) *inlier_mask = use;
  return out;
}

Eigen::Vector3d levelVelocityFromTranslation(const Eigen::Vector3d& p, const DepthGeometry& g, Eigen::Matrix3d* J) {
  const Eigen::Matrix3d Rl = (Eigen::AngleAxisd(g.pitch, Eigen::Vector3d::UnitY()) *
                              Eigen::AngleAxisd(g.roll, Eigen::Vector3d::UnitX()))
                                 .toRotationMatrix();
  const Eigen::Vector3d v_c = -g.R_c1c0.transpose() * p / g.dt_s;                // (7.45), in frame k−1
  const Eigen::Vector3d v_i = g.T_ic.R() * v_c - g.omega_i.cross(g.T_ic.p);     // (4.33)
  if (J) *J = -Rl * g.T_ic.R() * g.R_c1c0.transpose() / g.dt_s;
  return Rl * v_i;                                                               // (7.46), z kept
}

DepthVelocityResult depthVelocity(const FeatureFrame& f0, const FeatureFrame& f1, const DepthGeometry& g,
                                  const DepthVelocityOptions& options) {
  DepthVelocityResult out;
  if (!(g.dt_s > 0.0)) {
    out.rejected = "too few features";
    return out;
  }
  std::vector<DepthCorrespondence> cs;
  cs.reserve(f0.features.size());
  size_t j = 0;
  for (const FeatureObservation& a : f0.features) {  // both sorted by id
    while (j < f1.features.size() && f1.features[j].id < a.id) ++j;
    if (j == f1.features.size()) break;
    if (f1.features[j].id != a.id) continue;
    if (!std::isfinite(a.depth_m) || !(a.depth_m > 0.0)) continue;
    DepthCorrespondence c;
    c.h0 = Eigen::Vector3d(a.xn.x(), a.xn.y(), 1.0);
    c.d0 = a.depth_m;
    c.x1 = f1.features[j].xn;
    cs.push_back(c);
  }
  out.correspondences = static_cast<int>(cs.size());
  auto dv = solveDepthTranslation(cs, g.R_c1c0, options, &out.rejected);
  if (!dv) return out;
  Eigen::Matrix3d J;
  dv->v_l = levelVelocityFromTranslation(dv->p, g, &J);
  dv->cov = J * dv->cov_p * J.transpose();
  out.inliers = dv->inliers;
  out.velocity = dv;
  return out;
}

Eigen::Vector3d depthVelocityPrediction(const Eigen::VectorXd& x, const Eigen::Matrix3d& Rl, const Eigen::Vector3d& acc,
                                        double gravity, double half_dt) {
  const Eigen::Vector3d a_n = Rl * (acc - x.segment<3>(4)) - gravity * Eigen::Vector3d::UnitZ();
  return x.segment<3>(1) - half_dt * a_n;
}

}  // namespace msvio
