#pragma once
/// @file Latest-state covariance without inverting the whole Hessian (thesis 4.1).
///
/// With the wanted coordinates permuted to the bottom-right, H = L L^T (Cholesky) and
///   L = [L_11 0; L_21 L_22]  ⇒  (H^-1)_22 = (L_22 L_22^T)^-1 = L_22^-T L_22^-1,
/// because L_22 L_22^T is the Schur complement H_22 − H_21 H_11^-1 H_12. Only the small k×k
/// triangle L_22 is inverted. If the leading `num_diagonal` coordinates (e.g. inverse depths,
/// ordered first) have a diagonal mutual block, they are eliminated first in O(n²) — exactly the
/// first columns of the same Cholesky factorization — and the dense factorization runs on the rest.

#include <vector>

#include <Eigen/Core>

#include "msvio/core/status.h"

namespace msvio {

/// Covariance block (H^-1)[idx, idx] for the tangent coordinates `indices` of the information
/// matrix H (symmetric positive definite). Fails if H is not positive definite (e.g. gauge
/// freedom without a gauge prior).
Result<Eigen::MatrixXd> marginalCovariance(const Eigen::MatrixXd& H, const std::vector<int>& indices,
                                           int num_diagonal = 0);

/// Same for the contiguous block [start, start + size).
Result<Eigen::MatrixXd> blockCovariance(const Eigen::MatrixXd& H, int start, int size, int num_diagonal = 0);

}  // namespace msvio
