#pragma once
/// @file SlidingWindow's private types, shared by its two translation units: sliding_window.cpp
/// (window bookkeeping, trails, triangulation, marginalization) and sliding_window_solve.cpp
/// (building the optimization problem for Ceres or WindowSolver, the solves, information and
/// covariance). Not a public header.

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <map>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "msvio/backend/manifold.h"
#include "msvio/backend/sliding_window.h"

namespace msvio {

using TrailKey = std::pair<int, int64_t>;  // (camera, feature id)

struct SlidingWindow::Keyframe {
  Timestamp t_ns = 0;
  double pose[7] = {0, 0, 0, 0, 0, 0, 1};      // p (3), q (x y z w)
  double sb[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};  // v, b_a, b_ω
  std::optional<Preintegrator> imu_from_prev;
  std::map<TrailKey, Eigen::Vector2d> obs;

  Pose T_wb() const {
    return Pose(Eigen::Quaterniond(pose[6], pose[3], pose[4], pose[5]).normalized(),
                Eigen::Vector3d(pose[0], pose[1], pose[2]));
  }
  void setState(const NavState& x) {
    t_ns = x.t_ns;
    Eigen::Map<Eigen::Vector3d>{pose} = x.p;
    Eigen::Map<Eigen::Quaterniond>{pose + 3} = x.q.normalized();
    Eigen::Map<Eigen::Vector3d>{sb} = x.v;
    Eigen::Map<Eigen::Vector3d>{sb + 3} = x.b_a;
    Eigen::Map<Eigen::Vector3d>{sb + 6} = x.b_w;
  }
};

struct SlidingWindow::Trail {
  int cam_id = 0;
  int64_t id = 0;
  std::vector<Keyframe*> observers;  // window order; observers.front() is the anchor
  /// Landmark λ = [x, y, ρ]: point on the anchor camera's normalized plane and inverse depth,
  /// p_ci = [x, y, 1] / ρ. With the thesis' inverse-depth model [x, y] stays at the anchor
  /// observation (3.136); with the anchored-bearing model it is estimated
  /// (factors/anchored_reprojection_factor.h).
  double lm[3] = {0.0, 0.0, 0.0};
  bool has_landmark = false;
  /// The trail's landmark and observations took part in the last optimization (and survived its
  /// outlier check); only such trails are marginalized into the prior (marginalizeOldest).
  bool in_last_solve = false;
  double invDepth() const { return lm[2]; }
  Eigen::Vector3d anchorPoint() const { return Eigen::Vector3d(lm[0], lm[1], 1.0) / lm[2]; }  ///< p_ci [m]
};

struct SlidingWindow::Problem {
  /// with_ceres = false: only the cost functions are kept here (the native solver refers to them).
  explicit Problem(bool with_ceres) {
    if (with_ceres) problem = std::make_unique<ceres::Problem>(makeOptions());
  }
  static ceres::Problem::Options makeOptions() {
    ceres::Problem::Options o;
    o.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;  // one shared Cauchy loss below
    return o;
  }
  PoseManifold pose_manifold;
  std::unique_ptr<ceres::LossFunction> reprojection_loss;   // shared by every reprojection residual
  std::unique_ptr<ceres::Problem> problem;                  // Ceres path only
  std::vector<std::unique_ptr<ceres::CostFunction>> owned;  // native path: the cost functions
  // The landmarks are solved in this contiguous copy (3 values per trail, Trail::lm), not in the
  // trails: Ceres orders the blocks of one ordering group by address, so blocks in heap nodes
  // would make the elimination order (and the last bits of the solution) depend on allocation
  // history. Values 3i..3i+2 belong to landmark_trails[i]; landmark_blocks[i] is the block Ceres sees
  // (all 3 values, or only ρ for the inverse-depth model); optimize() writes the solution back.
  std::vector<double> landmark_values;
  std::vector<Trail*> landmark_trails;
  std::vector<double*> landmark_blocks;
  /// A residual of landmark i, with the window indices of its two poses (anchor residual of the
  /// anchored-bearing model: observer = −1, no pose).
  struct LandmarkResidual {
    ceres::ResidualBlockId id;
    int anchor;
    int observer;
  };
  std::vector<std::vector<LandmarkResidual>> landmark_residuals;  // parallel to landmark_values (Ceres path)
  std::vector<ceres::ResidualBlockId> state_residuals;      // IMU, priors, gauge: keyframe states only
  int num_reprojection = 0;
  int num_long_imu_skipped = 0;  // IMU factors left out for spanning more than max_imu_factor_dt_s
};

}  // namespace msvio
