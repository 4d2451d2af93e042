#pragma once
// Test helpers: tangent-space Jacobians of a ceres::CostFunction, analytic (J_ambient ·
// PlusJacobian, exactly what Ceres uses) and by central differences through the manifold Plus.

#include <vector>

#include <Eigen/Core>
#include <ceres/cost_function.h>

#include "msvio/backend/manifold.h"
#include "msvio/backend/marginalization.h"

namespace msvio::test {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

inline int tangentSize(BlockManifold kind, int ambient) {
  return kind == BlockManifold::kPose ? 6 : kind == BlockManifold::kQuaternion ? 3 : ambient;
}

inline void manifoldPlus(BlockManifold kind, int ambient, const double* x, const double* d, double* out) {
  switch (kind) {
    case BlockManifold::kPose:
      PoseManifold().Plus(x, d, out);
      break;
    case BlockManifold::kQuaternion:
      QuaternionManifold().Plus(x, d, out);
      break;
    case BlockManifold::kEuclidean:
      for (int i = 0; i < ambient; ++i) out[i] = x[i] + d[i];
      break;
  }
}

inline Eigen::MatrixXd plusJacobian(BlockManifold kind, int ambient, const double* x) {
  RowMatrix P(ambient, tangentSize(kind, ambient));
  switch (kind) {
    case BlockManifold::kPose:
      PoseManifold().PlusJacobian(x, P.data());
      break;
    case BlockManifold::kQuaternion:
      QuaternionManifold().PlusJacobian(x, P.data());
      break;
    case BlockManifold::kEuclidean:
      P.setIdentity();
      break;
  }
  return P;
}

/// Residual and analytic tangent Jacobians (one per block) of `f` at `x`.
inline bool analyticTangentJacobians(const ceres::CostFunction& f, const std::vector<std::vector<double>>& x,
                                     const std::vector<BlockManifold>& kinds, Eigen::VectorXd* r,
                                     std::vector<Eigen::MatrixXd>* J) {
  const int nr = f.num_residuals();
  std::vector<const double*> params;
  std::vector<RowMatrix> Ja(x.size());
  std::vector<double*> jp;
  for (size_t k = 0; k < x.size(); ++k) {
    params.push_back(x[k].data());
    Ja[k].resize(nr, static_cast<int>(x[k].size()));
    jp.push_back(Ja[k].data());
  }
  r->resize(nr);
  if (!f.Evaluate(params.data(), r->data(), jp.data())) return false;
  J->clear();
  for (size_t k = 0; k < x.size(); ++k) {
    J->push_back(Ja[k] * plusJacobian(kinds[k], static_cast<int>(x[k].size()), x[k].data()));
  }
  return true;
}

/// Central differences r(x ⊞ h e) − r(x ⊞ −h e) / 2h per tangent direction.
inline std::vector<Eigen::MatrixXd> numericTangentJacobians(const ceres::CostFunction& f,
                                                            const std::vector<std::vector<double>>& x,
                                                            const std::vector<BlockManifold>& kinds,
                                                            double h = 1e-6) {
  const int nr = f.num_residuals();
  std::vector<Eigen::MatrixXd> J;
  for (size_t k = 0; k < x.size(); ++k) {
    const int amb = static_cast<int>(x[k].size());
    const int tan = tangentSize(kinds[k], amb);
    Eigen::MatrixXd Jk(nr, tan);
    for (int c = 0; c < tan; ++c) {
      Eigen::VectorXd rp(nr), rm(nr);
      for (int sgn : {1, -1}) {
        std::vector<std::vector<double>> xp = x;
        Eigen::VectorXd d = Eigen::VectorXd::Zero(tan);
        d[c] = sgn * h;
        manifoldPlus(kinds[k], amb, x[k].data(), d.data(), xp[k].data());
        std::vector<const double*> params;
        for (auto& b : xp) params.push_back(b.data());
        f.Evaluate(params.data(), sgn > 0 ? rp.data() : rm.data(), nullptr);
      }
      Jk.col(c) = (rp - rm) / (2.0 * h);
    }
    J.push_back(Jk);
  }
  return J;
}

/// max_k |A_k − B_k| / max(1, |A_k|).
inline double maxRelativeDifference(const std::vector<Eigen::MatrixXd>& A, const std::vector<Eigen::MatrixXd>& B) {
  double worst = 0.0;
  for (size_t k = 0; k < A.size(); ++k) {
    worst = std::max(worst, (A[k] - B[k]).norm() / std::max(1.0, A[k].norm()));
  }
  return worst;
}

inline std::vector<double> toVec(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

}  // namespace msvio::test
