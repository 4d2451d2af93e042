#pragma once
// Test helpers: random poses, and the thesis' 6.3 setting — a robot with a forward and a
// downward camera flying down a 4 m × 2 m × 2 m hallway with features on every surface.
#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <vector>

#include "msvio/core/pose.h"
#include "msvio/core/so3.h"
#include "msvio/selection/information_gain.h"

namespace msvio::test {

inline Pose randomPose(std::mt19937& rng, double extent) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Eigen::Vector3d phi(u(rng), u(rng), u(rng));
  return Pose(expQuat(Eigen::Vector3d(phi)), extent * Eigen::Vector3d(u(rng), u(rng), u(rng)));
}

/// Forward (optical axis = body x) and downward (optical axis = −z) cameras, EuRoC-like intrinsics.
inline std::vector<selection::PredictionCamera> forwardAndDownCameras() {
  selection::PredictionCamera fwd;
  Eigen::Matrix3d R_bc;
  R_bc << 0, 0, 1, -1, 0, 0, 0, -1, 0;  // camera z → body x, camera x → −body y, camera y → −body z
  fwd.T_bc = Pose(Eigen::Quaterniond(R_bc), Eigen::Vector3d(0.1, 0, 0));
  selection::PredictionCamera down = fwd;
  Eigen::Matrix3d R_bd;
  R_bd << 0, -1, 0, -1, 0, 0, 0, 0, -1;  // camera z → −body z, camera x → −body y, camera y → −body x
  down.T_bc = Pose(Eigen::Quaterniond(R_bd), Eigen::Vector3d(0, 0, -0.05));
  return {fwd, down};
}

/// Features on the floor, ceiling and side walls of a hallway x ∈ [0, length], y ∈ [−1, 1],
/// z ∈ [0, 2] (6.3), `per_m2` per square metre, and extending `ahead` metres beyond it.
inline std::vector<Eigen::Vector3d> hallwayFeatures(std::mt19937& rng, double length, double per_m2) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Vector3d> out;
  const int n = static_cast<int>(per_m2 * length * 2.0);
  for (int i = 0; i < n; ++i) {
    const double x = length * u(rng);
    out.emplace_back(x, -1.0 + 2.0 * u(rng), 0.0);  // floor
    out.emplace_back(x, -1.0 + 2.0 * u(rng), 2.0);  // ceiling
    out.emplace_back(x, -1.0, 2.0 * u(rng));        // right wall
    out.emplace_back(x, 1.0, 2.0 * u(rng));         // left wall
  }
  return out;
}

/// n body poses down the hallway's centre line at height z, facing +x, `step` metres apart.
inline std::vector<Pose> hallwayPoses(int n, double x0, double step, double z) {
  std::vector<Pose> out;
  for (int k = 1; k <= n; ++k)
    out.emplace_back(Eigen::Quaterniond::Identity(), Eigen::Vector3d(x0 + k * step, 0, z));
  return out;
}

}  // namespace msvio::test
