#pragma once
// Test helpers: tangent-space Jacobians of a ceres::CostFunction, analytic (J_ambient ·
// PlusJacobian, exactly what Ceres uses) and by central differences through the manifold Plus,
// and the one check every factor test uses, EXPECT_FACTOR_JACOBIANS (below).

#include <algorithm>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <ceres/cost_function.h>
#include <gtest/gtest.h>

#include "imu/analytic_trajectory.h"
#include "msvio/backend/manifold.h"
#include "msvio/backend/marginalization.h"
#include "msvio/core/pose.h"
#include "msvio/core/so3.h"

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

/// Tolerances of factorJacobiansMatch.
struct JacobianTolerances {
  double numeric = 1e-6;   ///< max relative difference to central differences
  double oracle = 1e-10;   ///< max relative difference to the oracle's (autodiff twin's) Jacobians
  double residual = 1e-9;  ///< |r − r_oracle| / max(1, |r|)
  double step = 1e-6;      ///< central-difference step in the tangent space
};

/// The largest differences factorJacobiansMatch found (for reporting).
struct JacobianErrors {
  double numeric = 0.0;
  double oracle = 0.0;
};

/// Checks the analytic tangent Jacobians of `f` at `x` against central differences and, when
/// `oracle` is given (an autodiff twin of the same residual), its residual and Jacobians.
/// Use through EXPECT_FACTOR_JACOBIANS; `errors` (optional) receives the differences found.
inline ::testing::AssertionResult factorJacobiansMatch(const ceres::CostFunction& f,
                                                       const ceres::CostFunction* oracle,
                                                       const std::vector<std::vector<double>>& x,
                                                       const std::vector<BlockManifold>& kinds,
                                                       const JacobianTolerances& tol = {},
                                                       JacobianErrors* errors = nullptr) {
  Eigen::VectorXd r;
  std::vector<Eigen::MatrixXd> J;
  if (!analyticTangentJacobians(f, x, kinds, &r, &J)) return ::testing::AssertionFailure() << "Evaluate failed";
  const double e_nd = maxRelativeDifference(numericTangentJacobians(f, x, kinds, tol.step), J);
  if (errors != nullptr) errors->numeric = e_nd;
  if (!(e_nd < tol.numeric)) {
    return ::testing::AssertionFailure() << "Jacobian vs central differences: " << e_nd << " >= " << tol.numeric;
  }
  if (oracle == nullptr) return ::testing::AssertionSuccess();
  Eigen::VectorXd r_o;
  std::vector<Eigen::MatrixXd> J_o;
  if (!analyticTangentJacobians(*oracle, x, kinds, &r_o, &J_o)) {
    return ::testing::AssertionFailure() << "oracle Evaluate failed";
  }
  const double e_r = (r - r_o).norm() / std::max(1.0, r.norm());
  if (!(e_r < tol.residual)) {
    return ::testing::AssertionFailure() << "residual vs oracle: " << e_r << " >= " << tol.residual;
  }
  const double e_o = maxRelativeDifference(J_o, J);
  if (errors != nullptr) errors->oracle = e_o;
  if (!(e_o < tol.oracle)) {
    return ::testing::AssertionFailure() << "Jacobian vs oracle: " << e_o << " >= " << tol.oracle;
  }
  return ::testing::AssertionSuccess();
}

/// EXPECT_FACTOR_JACOBIANS(factor, oracle_or_nullptr, x, kinds[, tolerances[, errors]]).
#define EXPECT_FACTOR_JACOBIANS(...) EXPECT_TRUE(::msvio::test::factorJacobiansMatch(__VA_ARGS__))

// Random states for the factor tests (randVec: imu/analytic_trajectory.h).
inline Pose randomPose(std::mt19937& rng, double pscale, double rscale) {
  return Pose(expQuat(randVec(rng, rscale)), randVec(rng, pscale));
}
inline std::vector<double> poseVec(const Pose& T) {
  return {T.p.x(), T.p.y(), T.p.z(), T.q.x(), T.q.y(), T.q.z(), T.q.w()};
}

}  // namespace msvio::test
