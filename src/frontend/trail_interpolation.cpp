// Image-plane feature-trail interpolation, eqs. 5.4-5.5 (frontend/trail_interpolation.h).
#include "msvio/frontend/trail_interpolation.h"

namespace msvio {
namespace {

// Stamps relative to t, in seconds: differences of int64 nanoseconds are exact, so the weights
// do not lose digits to the ~1e18 ns epoch of the stamps.
double rel(Timestamp tau, Timestamp t) { return toSec(tau - t); }

}  // namespace

Eigen::Vector2d linearTrailWeights(Timestamp t, Timestamp tau_j, Timestamp tau_j1) {
  const double a = rel(tau_j, t), b = rel(tau_j1, t);  // τ − t
  // (t − τ_{j+1})/(τ_j − τ_{j+1}) and (t − τ_j)/(τ_{j+1} − τ_j)  (5.4)
  return Eigen::Vector2d(-b / (a - b), -a / (b - a));
}

Eigen::Vector3d quadraticTrailWeights(Timestamp t, Timestamp tau_jm1, Timestamp tau_j, Timestamp tau_j1) {
  const double a = rel(tau_jm1, t), b = rel(tau_j, t), c = rel(tau_j1, t);
  // ℓ_{j−1}(t) = (t − τ_j)(t − τ_{j+1}) / ((τ_{j−1} − τ_j)(τ_{j−1} − τ_{j+1})), and cyclically (5.5).
  return Eigen::Vector3d((b * c) / ((a - b) * (a - c)), (a * c) / ((b - a) * (b - c)),
                         (a * b) / ((c - a) * (c - b)));
}

Eigen::Vector4d cubicTrailWeights(Timestamp t, Timestamp tau_jm2, Timestamp tau_jm1, Timestamp tau_j,
                                  Timestamp tau_j1) {
  const double s[4] = {rel(tau_jm2, t), rel(tau_jm1, t), rel(tau_j, t), rel(tau_j1, t)};
  Eigen::Vector4d w;
  for (int i = 0; i < 4; ++i) {
    // ℓ_i(t) = Π_{k≠i} (t − τ_k) / (τ_i − τ_k), with τ − t = s: (t − τ_k) = −s_k.
    double num = 1.0, den = 1.0;
    for (int k = 0; k < 4; ++k) {
      if (k == i) continue;
      num *= -s[k];
      den *= s[i] - s[k];
    }
    w[i] = num / den;
  }
  return w;
}

Eigen::Vector2d interpolateTrailLinear(Timestamp t, Timestamp tau_j, const Eigen::Vector2d& h_j,
                                       Timestamp tau_j1, const Eigen::Vector2d& h_j1) {
  const Eigen::Vector2d w = linearTrailWeights(t, tau_j, tau_j1);
  return w[0] * h_j + w[1] * h_j1;
}

Eigen::Vector2d interpolateTrailQuadratic(Timestamp t, Timestamp tau_jm1, const Eigen::Vector2d& h_jm1,
                                          Timestamp tau_j, const Eigen::Vector2d& h_j, Timestamp tau_j1,
                                          const Eigen::Vector2d& h_j1) {
  const Eigen::Vector3d w = quadraticTrailWeights(t, tau_jm1, tau_j, tau_j1);
  return w[0] * h_jm1 + w[1] * h_j + w[2] * h_j1;
}

}  // namespace msvio
