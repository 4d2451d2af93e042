#pragma once
/// @file SlidingWindow's private types, shared by its two translation units: sliding_window.cpp
/// (window bookkeeping, trails, triangulation, marginalization) and sliding_window_solve.cpp
/// (building the optimization problem for Ceres or WindowSolver, the solves, information and
/// covariance). Not a public header.

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <initializer_list>
#include <map>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "msvio/backend/manifold.h"
#include "msvio/backend/marginalization.h"
#include "msvio/backend/sliding_window.h"

namespace msvio {

using TrailKey = std::pair<int, int64_t>;  // (camera, feature id)

struct SlidingWindow::Keyframe {
  Timestamp t_ns = 0;
  double pose[7] = {0, 0, 0, 0, 0, 0, 1};      // p (3), q (x y z w)
  double sb[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};  // v, b_a, b_ω
  std::optional<Preintegrator> imu_from_prev;
  std::map<TrailKey, Eigen::Vector2d> obs;
  /// Synchronized stereo (5.1.1): a trail's observation by another camera of this keyframe
  /// (WindowObservation::landmark_cam), kept only while the keyframe holds the trail's own one.
  struct CrossObservation {
    int cam = 0;
    Eigen::Vector2d xn = Eigen::Vector2d::Zero();
  };
  std::map<TrailKey, CrossObservation> cross;
  /// Pose interpolation (App. F): observations made at t_ns + dt [s] (WindowObservation::dt_s);
  /// the others are at t_ns.
  std::map<TrailKey, double> obs_dt;
  /// observation_pose_from_imu: the body motion from t_ns to t_ns + dt (SlidingWindow::
  /// observationOffset), cached per dt together with what it was computed from (this keyframe's
  /// pose, v and biases, the neighbouring keyframe's pose) so that it follows the estimate.
  static constexpr size_t kOffsetStateSize = 23;
  struct ImuOffset {
    double dt_s = 0.0;
    std::array<double, kOffsetStateSize> state{};
    Pose T_bt;
  };
  mutable std::vector<ImuOffset> imu_offsets;
  /// Observations with an extra σ (WindowObservation::sigma_xn); the others have the pixel noise.
  std::map<TrailKey, double> obs_sigma;
  /// Forgets the keyframe's observations of trail `key` (its own and the cross-camera one).
  void erase(const TrailKey& key) {
    obs.erase(key);
    cross.erase(key);
    obs_dt.erase(key);
    obs_sigma.erase(key);
  }
  /// Normalized-plane velocities of the observations (E.16), kept only while the time offset is
  /// estimated.
  std::map<TrailKey, Eigen::Vector2d> velocity;
  /// The time-offset estimate t_ns was fixed with (d_i of E.19) [s].
  double time_offset_s = 0.0;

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
  /// Sum and count of the trail's known Shi-Tomasi scores (WindowObservation::quality > 0), over
  /// every observation it was given: TrailCandidate::quality is their mean.
  double quality_sum = 0.0;
  int quality_count = 0;
  double invDepth() const { return lm[2]; }
  Eigen::Vector3d anchorPoint() const { return Eigen::Vector3d(lm[0], lm[1], 1.0) / lm[2]; }  ///< p_ci [m]
};

/// One description of the window's least-squares problem (the solve's, or the part that
/// marginalization takes): parameter blocks and residual blocks, built once by the describe*
/// functions (sliding_window_solve.cpp) and consumed by the Ceres problem, the native WindowSolver
/// and the MarginalizationBuilder.
struct SlidingWindow::Problem {
  enum class BlockKind { kPose, kSpeedBias, kGlobal, kLandmark };
  struct Block {
    BlockKind kind;
    int index;  // keyframe, global block (per problem, in order), or landmark (landmark_trails)
    ParameterBlockInfo info;  // info.address: the values (keyframe arrays, calibration, landmark_values)
    double* address() const { return const_cast<double*>(info.address); }
  };
  /// Which term a residual belongs to (marginalization takes them in its own order).
  enum class Term { kImu, kTrail, kFirstWindowPrior };
  struct Residual {
    const ceres::CostFunction* cost;
    const ceres::LossFunction* loss;
    std::array<int, 5> blocks;  // indices into Problem::blocks, in the cost function's block order
    int num_blocks;
    int landmark;  // index into landmark_trails, −1: none
    Term term;
  };
  struct PriorTerm {
    std::shared_ptr<const MarginalizationPrior> prior;
    std::vector<int> blocks;  // Problem::blocks of prior->blocks
  };

  Problem() = default;
  static ceres::Problem::Options ceresOptions() {
    ceres::Problem::Options o;
    o.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;  // `owned` holds them
    o.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;  // one shared Cauchy loss
    return o;
  }
  Problem(const Problem&) = delete;
  Problem& operator=(const Problem&) = delete;

  std::vector<Block> blocks;
  std::vector<Residual> residuals;
  std::vector<PriorTerm> priors;
  int num_globals = 0;
  std::vector<std::unique_ptr<ceres::CostFunction>> owned;  // every cost function of the description
  std::unique_ptr<ceres::LossFunction> reprojection_loss;   // shared by every reprojection residual
  // The landmarks are solved in this contiguous copy (3 values per trail, Trail::lm), not in the
  // trails: Ceres orders the blocks of one ordering group by address, so blocks in heap nodes
  // would make the elimination order (and the last bits of the solution) depend on allocation
  // history. Values 3i..3i+2 belong to landmark_trails[i]; landmark block i is all 3 values or
  // only ρ (inverse-depth model); the solves write the solution back.
  std::vector<double> landmark_values;
  std::vector<Trail*> landmark_trails;
  std::vector<int> landmark_block;  // per landmark: its index in blocks
  int num_reprojection = 0;
  int num_long_imu_skipped = 0;  // IMU factors left out for spanning more than max_imu_factor_dt_s

  // Ceres consumer (toCeres): the problem and the residual block ids, parallel to residuals, then
  // one per prior.
  PoseManifold pose_manifold;
  std::unique_ptr<ceres::Problem> problem;
  std::vector<ceres::ResidualBlockId> residual_ids;
  std::vector<ceres::ResidualBlockId> prior_ids;

  int addBlock(BlockKind kind, int index, const ParameterBlockInfo& info) {
    blocks.push_back({kind, index, info});
    return static_cast<int>(blocks.size()) - 1;
  }
  int findBlock(const double* address) const {
    for (size_t i = 0; i < blocks.size(); ++i) {
      if (blocks[i].info.address == address) return static_cast<int>(i);
    }
    return -1;
  }
  void addResidual(std::unique_ptr<ceres::CostFunction> cost, const ceres::LossFunction* loss, const int* block_ids,
                   int num_blocks, int landmark, Term term) {
    Residual r{cost.get(), loss, {}, num_blocks, landmark, term};
    std::copy(block_ids, block_ids + num_blocks, r.blocks.begin());
    residuals.push_back(r);
    owned.push_back(std::move(cost));
  }
  void addResidual(std::unique_ptr<ceres::CostFunction> cost, const ceres::LossFunction* loss,
                   std::initializer_list<int> block_ids, int landmark, Term term) {
    addResidual(std::move(cost), loss, block_ids.begin(), static_cast<int>(block_ids.size()), landmark, term);
  }
};

}  // namespace msvio
