#pragma once
/// @file Association of an estimated trajectory with ground truth: the ground truth is
/// interpolated at the estimate's (time-corrected) stamps over the overlap interval only
/// (thesis H.2). Positions: local linear or cubic Hermite (Catmull-Rom tangents) interpolation;
/// rotations: SLERP.

#include <cstddef>
#include <string>
#include <vector>

#include "msvio/core/params.h"
#include "msvio/core/pose.h"
#include "msvio/core/status.h"
#include "msvio/io/trajectory_io.h"

namespace msvio::eval {

/// Options of the ground-truth interpolation.
struct AssociationOptions {
  std::string interpolation = "linear";  ///< position interpolation: linear | cubic
  double max_gt_gap = 0.25;              ///< [s] estimate poses inside a longer ground-truth gap are dropped

  template <class V>
  void visitFields(V& v) {
    v("interpolation", interpolation, "[-] ground-truth position interpolation (rotation is always SLERP)",
      Constraint::oneOf({"linear", "cubic"}));
    v("max_gt_gap", max_gt_gap, "[s] longest ground-truth sample gap bridged by interpolation",
      Constraint::positive());
  }
};

/// Estimate poses paired with ground truth interpolated at the same (ground-truth clock) times.
struct Association {
  Trajectory est;                    ///< estimate poses, stamps shifted onto the ground-truth clock
  Trajectory gt;                     ///< ground truth interpolated at est[i].t_ns
  std::vector<std::size_t> est_index;  ///< index of est[i] in the input estimate
  bool gt_has_rotation = true;
  Timestamp overlap_begin_ns = 0;    ///< [max(t_est,start, t_gt,start), min(t_est,end, t_gt,end)]
  Timestamp overlap_end_ns = 0;
  std::size_t dropped_before = 0;    ///< estimate poses before the ground truth starts
  std::size_t dropped_after = 0;     ///< estimate poses after the ground truth ends
  std::size_t dropped_gap = 0;       ///< estimate poses inside a ground-truth gap > max_gt_gap
};

/// Interpolates `gt` (strictly increasing stamps) at time t; false outside its span or in a gap.
/// `hint` is a search start index updated for monotone queries (may be null).
bool interpolatePose(const Trajectory& gt, Timestamp t_ns, bool cubic, double max_gap_s, Pose* out,
                     std::size_t* hint = nullptr);

/// Pairs each estimate pose (stamp + time_offset_s, i.e. t_gt = t_est + offset) with the
/// interpolated ground truth. Errors: empty input, or no estimate pose inside the overlap.
Result<Association> associate(const Trajectory& est, const io::GroundTruth& gt, double time_offset_s,
                              const AssociationOptions& options);

}  // namespace msvio::eval
