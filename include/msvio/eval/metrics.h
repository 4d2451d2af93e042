#pragma once
/// @file Trajectory error metrics on associated, aligned pose pairs (thesis H.4): absolute
/// trajectory error (H.13, H.14), final position drift (H.4.2) and relative pose error over
/// sub-trajectory lengths as KITTI / rpg_trajectory_evaluation report it.

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "msvio/core/params.h"
#include "msvio/core/pose.h"
#include "msvio/core/status.h"
#include "msvio/eval/statistics.h"

namespace msvio::eval {

/// Sub-trajectory lengths of the relative pose error.
struct RpeOptions {
  std::vector<double> lengths;  ///< [m] explicit lengths; empty = use length_fractions
  std::vector<double> length_fractions = {0.1, 0.2, 0.3, 0.4, 0.5};  ///< [-] of the ground-truth path length
  int stride = 1;               ///< [-] every stride-th pose starts a sub-trajectory

  template <class V>
  void visitFields(V& v) {
    v("lengths", lengths, "[m] sub-trajectory lengths (empty: fractions of the path length)",
      Constraint::positive());
    v("length_fractions", length_fractions, "[-] sub-trajectory lengths as fractions of the path length",
      Constraint::range(1e-6, 1.0));
    v("stride", stride, "[-] start a sub-trajectory at every stride-th pose", Constraint::range(1, 1e9));
  }
};

/// Absolute trajectory error (H.13, H.14).
struct AteResult {
  ErrorStats translation;   ///< ||p_al − p_gt|| [m]; rmse is ATE_pos (H.13)
  ErrorStats rotation;      ///< angle of R_gt^T R_al [deg]; rmse is ATE_rot (H.14); empty without gt rotation
  bool has_rotation = true;
};

/// Final position drift (H.4.2).
struct DriftResult {
  Eigen::Vector3d final_error = Eigen::Vector3d::Zero();  ///< p_al(t_n) − p_gt(t_n) [m]
  double final_drift = 0.0;        ///< ||p_al(t_n) − p_gt(t_n)|| [m]
  double gt_path_length = 0.0;     ///< [m] over the associated ground-truth poses
  double est_path_length = 0.0;    ///< [m] over the aligned estimate poses
  double drift_percent = 0.0;      ///< 100 * final_drift / gt_path_length [%]
};

/// Relative pose error for one sub-trajectory length.
struct RpeSegment {
  double length = 0.0;          ///< [m] nominal sub-trajectory length d
  double fraction = 0.0;        ///< [-] d / path length
  std::size_t pairs = 0;        ///< sub-trajectories evaluated
  ErrorStats translation;       ///< ||trans(E)|| [m], E = (T_gt,i^-1 T_gt,j)^-1 (T_al,i^-1 T_al,j)
  ErrorStats translation_percent;  ///< 100 * ||trans(E)|| / d [%]
  ErrorStats rotation;          ///< angle(E) [deg]; empty without gt rotation
  ErrorStats rotation_per_m;    ///< angle(E) / d [deg/m]
};

/// Cumulative path length [m] at each pose (0 at the first).
std::vector<double> cumulativePathLength(const Trajectory& traj);

/// Rotation angle between two orientations [rad], |Log(a^-1 b)| (the arccos of (H.14)).
double rotationAngle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

/// ATE (H.13, H.14) of aligned estimate poses against ground truth (equal length).
AteResult computeAte(const Trajectory& aligned, const Trajectory& gt, bool gt_has_rotation);

/// Final drift and path lengths (H.4.2).
DriftResult computeDrift(const Trajectory& aligned, const Trajectory& gt);

/// Sub-trajectory lengths [m] from the options and the ground-truth path length; fractions
/// are reported alongside (lengths given in metres get fraction = d / path length).
std::vector<std::pair<double, double>> rpeLengths(const RpeOptions& options, double gt_path_length);

/// RPE for every length: for each start i (stride apart), j is the first pose with
/// path(j) − path(i) >= d. Without ground-truth rotation the translation error is
/// ||(p_al,j − p_al,i) − (p_gt,j − p_gt,i)|| and rotation stays empty.
Result<std::vector<RpeSegment>> computeRpe(const Trajectory& aligned, const Trajectory& gt, bool gt_has_rotation,
                                           const RpeOptions& options);

}  // namespace msvio::eval
