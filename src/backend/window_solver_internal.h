#pragma once
/// @file WindowSolver's private helpers shared by its translation units (not a public header).

#include <Eigen/Core>

namespace msvio::window_solver_detail {

/// Mirrors the lower triangle of a square matrix into its upper triangle.
inline void copyLowerToUpper(Eigen::MatrixXd& A) {
  for (Eigen::Index c = 1; c < A.cols(); ++c) {
    for (Eigen::Index r = 0; r < c; ++r) A(r, c) = A(c, r);
  }
}

}  // namespace msvio::window_solver_detail
