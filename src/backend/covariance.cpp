#include "msvio/backend/covariance.h"

#include <cmath>

#include <Eigen/Cholesky>

namespace msvio {

Result<Eigen::MatrixXd> marginalCovariance(const Eigen::MatrixXd& H, const std::vector<int>& indices,
                                           int num_diagonal) {
  const int n = static_cast<int>(H.rows());
  const int k = static_cast<int>(indices.size());
  if (H.cols() != n || k == 0 || k > n || num_diagonal < 0 || num_diagonal > n - k) {
    return Status::Error("marginalCovariance: bad sizes");
  }
  // Permutation: the other coordinates in their order (diagonal ones first), then `indices`.
  std::vector<int> is_wanted(n, 0);
  for (int i : indices) {
    if (i < 0 || i >= n || is_wanted[i]) return Status::Error("marginalCovariance: bad or repeated index");
    if (i < num_diagonal) return Status::Error("marginalCovariance: wanted index inside the diagonal block");
    is_wanted[i] = 1;
  }
  std::vector<int> perm;
  perm.reserve(n);
  for (int i = 0; i < n; ++i) {
    if (!is_wanted[i]) perm.push_back(i);
  }
  for (int i : indices) perm.push_back(i);

  // Eliminate the diagonal block D analytically: S = H_oo − H_od D^-1 H_do over the remaining
  // coordinates (the trailing part of the Cholesky factorization after its first columns).
  const int d = num_diagonal;
  const int r = n - d;
  Eigen::MatrixXd S(r, r);
  for (int a = 0; a < r; ++a) {
    for (int b = 0; b < r; ++b) S(a, b) = H(perm[d + a], perm[d + b]);
  }
  // Each diagonal coordinate i contributes the rank-1 term h_i h_i^T / D_ii, where h_i (its coupling
  // row) is sparse (an inverse depth couples to the few poses observing it): update on its support.
  for (int i = 0; i < d; ++i) {
    for (int j = 0; j < i; ++j) {
      if (H(perm[i], perm[j]) != 0.0) {
        return Status::Errorf("marginalCovariance: the leading {} coordinates are not mutually uncoupled", d);
      }
    }
  }
  std::vector<int> nz;
  nz.reserve(r);
  Eigen::VectorXd h(r);
  for (int i = 0; i < d; ++i) {
    const double Dii = H(perm[i], perm[i]);
    if (!(Dii > 0.0)) return Status::Error("marginalCovariance: non-positive diagonal entry");
    nz.clear();
    for (int b = 0; b < r; ++b) {
      h[b] = H(perm[i], perm[d + b]);
      if (h[b] != 0.0) nz.push_back(b);
    }
    const double inv = 1.0 / Dii;
    for (int a : nz) {
      const double ha = h[a] * inv;
      for (int b : nz) S(b, a) -= ha * h[b];
    }
  }
  // Jacobi scaling S̃ = D^-½ S D^-½ before the factorization: window Hessians mix bias random-walk
  // weights (~1e11) with weakly observed directions (~1e-4), and the scaling removes the part of
  // that spread that is only units. (H^-1)_22 = D_22^-½ (S̃^-1)_22 D_22^-½.
  Eigen::VectorXd dinv(r);
  for (int a = 0; a < r; ++a) {
    if (!(S(a, a) > 0.0)) return Status::Error("marginalCovariance: information matrix is not positive definite");
    dinv[a] = 1.0 / std::sqrt(S(a, a));
  }
  S = dinv.asDiagonal() * S * dinv.asDiagonal();
  Eigen::LLT<Eigen::MatrixXd> llt(S);
  if (llt.info() != Eigen::Success) {
    return Status::Error("marginalCovariance: information matrix is not positive definite");
  }
  // Only the trailing k×k triangle of L is inverted.
  const Eigen::MatrixXd L22 = llt.matrixL().toDenseMatrix().bottomRightCorner(k, k);
  const Eigen::MatrixXd L22_inv = L22.triangularView<Eigen::Lower>().solve(Eigen::MatrixXd::Identity(k, k));
  const Eigen::MatrixXd W = L22_inv * dinv.tail(k).asDiagonal();
  return Eigen::MatrixXd(W.transpose() * W);
}

Result<Eigen::MatrixXd> blockCovariance(const Eigen::MatrixXd& H, int start, int size, int num_diagonal) {
  std::vector<int> idx(size);
  for (int i = 0; i < size; ++i) idx[i] = start + i;
  return marginalCovariance(H, idx, num_diagonal);
}

}  // namespace msvio
