#pragma once
/// @file Trajectory alignment (thesis H.3): the transform S = (s, ΔR, Δp) that expresses the
/// estimate in the ground-truth frame, p_al = s ΔR p_est + Δp, R_al = ΔR R_est (H.1–H.3).
///  - "4dof-initial": position + yaw from the first associated pose pair (H.4–H.6);
///  - "4dof": position + yaw, closed-form least squares over many positions (H.7–H.12);
///  - "se3" / "sim3": Umeyama over many positions, without / with scale (Eigen::umeyama);
///  - "none": identity.
/// The poses used by the multi-position methods are chosen by AlignmentOptions::subset.

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "msvio/core/params.h"
#include "msvio/core/pose.h"
#include "msvio/core/status.h"

namespace msvio::eval {

struct AlignmentOptions {
  std::string method = "4dof";  ///< 4dof-initial | 4dof | se3 | sim3 | none
  std::string subset = "all";   ///< all | first (first `first_duration` s) | even (`even_count` evenly spaced)
  double first_duration = 10.0;  ///< [s] used when subset = first
  int even_count = 100;          ///< [-] used when subset = even

  template <class V>
  void visitFields(V& v) {
    v("method", method, "[-] alignment transform (H.3)",
      Constraint::oneOf({"4dof-initial", "4dof", "se3", "sim3", "none"}));
    v("subset", subset, "[-] poses used by the multi-position methods",
      Constraint::oneOf({"all", "first", "even"}));
    v("first_duration", first_duration, "[s] length of the initial segment used when subset = first",
      Constraint::positive());
    v("even_count", even_count, "[-] number of evenly spaced poses used when subset = even",
      Constraint::range(2, 1e9));
  }
};

/// A similarity transform x_gt = scale * R * x_est + t.
struct Alignment {
  std::string method;
  double scale = 1.0;                                   ///< [-] 1 except for sim3
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();      ///< ΔR
  Eigen::Vector3d t = Eigen::Vector3d::Zero();          ///< Δp [m]
  double yaw = 0.0;                                     ///< [rad] Δψ (4-DOF methods; yawOf(R) otherwise)
  std::size_t num_used = 0;                             ///< pose pairs the alignment was computed from

  Eigen::Vector3d applyPosition(const Eigen::Vector3d& p) const { return scale * (R * p) + t; }
  Pose apply(const Pose& T) const {
    return Pose(Eigen::Quaterniond(R * T.q.toRotationMatrix()).normalized(), applyPosition(T.p));
  }
};

/// Indices of the pose pairs used for alignment: all, those within `first_duration` of the
/// first stamp, or `even_count` evenly spaced (always including the first and last).
std::vector<std::size_t> selectAlignmentSubset(const std::vector<Timestamp>& t_ns, const AlignmentOptions& options);

/// H.4–H.6: yaw and translation from one pose pair (roll and pitch are left untouched).
Alignment align4DofInitial(const Pose& est0, const Pose& gt0);

/// H.7–H.12: closed-form minimizer of Σ ||Rz(Δψ) p_est + Δp − p_gt||². Needs >= 2 points.
/// Note (H.8) in the thesis reads atan2(p12 − p21, p11 − p22); the minimizer is
/// atan2(p12 − p21, p11 + p22) (docs/eval.md derives it), which is what is implemented.
Result<Alignment> align4DofPositions(const std::vector<Eigen::Vector3d>& p_est, const std::vector<Eigen::Vector3d>& p_gt);

/// Umeyama SE(3) (with_scale = false) or Sim(3) alignment of positions. Needs >= 3 points.
Result<Alignment> alignUmeyama(const std::vector<Eigen::Vector3d>& p_est, const std::vector<Eigen::Vector3d>& p_gt,
                               bool with_scale);

/// Computes the alignment chosen in `options` from associated pose pairs (equal length).
Result<Alignment> computeAlignment(const Trajectory& est, const Trajectory& gt, bool gt_has_rotation,
                                   const AlignmentOptions& options);

}  // namespace msvio::eval
