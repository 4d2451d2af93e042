#pragma once
/// @file Image-plane feature-trail interpolation (thesis 5.2.1): a secondary camera's feature
/// observation at a master keyframe's time, from the secondary frames whose stamps bracket it.
///
/// With τ_j ≤ t < τ_{j+1} (IMU-clock stamps) and h(τ) a feature's normalized-plane point,
///   linear    (5.4): h(t) = (t − τ_{j+1})/(τ_j − τ_{j+1}) h(τ_j) + (t − τ_j)/(τ_{j+1} − τ_j) h(τ_{j+1})
///   quadratic (5.5): the Lagrange polynomial through (τ_{j−1}, h_{j−1}), (τ_j, h_j), (τ_{j+1}, h_{j+1}).
/// Linear is exact for a point moving at constant velocity on the image plane, quadratic for
/// constant acceleration (tested). Componentwise, in the undistorted normalized plane (the
/// coordinates the window's reprojection factors use). Eigen only (no OpenCV).

#include <Eigen/Core>

#include "msvio/core/time.h"

namespace msvio {

/// The Lagrange weights of (5.4): h(t) = w[0] h(τ_j) + w[1] h(τ_{j+1}). Requires τ_j ≠ τ_{j+1}.
Eigen::Vector2d linearTrailWeights(Timestamp t, Timestamp tau_j, Timestamp tau_j1);
/// The Lagrange weights of (5.5): h(t) = w[0] h(τ_{j−1}) + w[1] h(τ_j) + w[2] h(τ_{j+1}). Requires
/// three distinct stamps.
Eigen::Vector3d quadraticTrailWeights(Timestamp t, Timestamp tau_jm1, Timestamp tau_j, Timestamp tau_j1);

/// Lagrange weights through four frames, τ_{j−2} .. τ_{j+1} (not in the thesis: the next order
/// after 5.5, used only to estimate the quadratic interpolant's error). Requires distinct stamps.
Eigen::Vector4d cubicTrailWeights(Timestamp t, Timestamp tau_jm2, Timestamp tau_jm1, Timestamp tau_j,
                                  Timestamp tau_j1);

/// (5.4) evaluated at t.
Eigen::Vector2d interpolateTrailLinear(Timestamp t, Timestamp tau_j, const Eigen::Vector2d& h_j,
                                       Timestamp tau_j1, const Eigen::Vector2d& h_j1);
/// (5.5) evaluated at t.
Eigen::Vector2d interpolateTrailQuadratic(Timestamp t, Timestamp tau_jm1, const Eigen::Vector2d& h_jm1,
                                          Timestamp tau_j, const Eigen::Vector2d& h_j, Timestamp tau_j1,
                                          const Eigen::Vector2d& h_j1);

}  // namespace msvio
