#include "msvio/eval/association.h"

#include <algorithm>

#include <fmt/format.h>

namespace msvio::eval {
namespace {

/// Catmull-Rom style tangent at sample i for non-uniform times [m/s].
Eigen::Vector3d tangent(const Trajectory& gt, std::size_t i) {
  const std::size_t a = i == 0 ? 0 : i - 1;
  const std::size_t b = std::min(i + 1, gt.size() - 1);
  if (a == b) return Eigen::Vector3d::Zero();
  return (gt[b].pose.p - gt[a].pose.p) / toSec(gt[b].t_ns - gt[a].t_ns);
}

}  // namespace

bool interpolatePose(const Trajectory& gt, Timestamp t_ns, bool cubic, double max_gap_s, Pose* out,
                     std::size_t* hint) {
  if (gt.empty() || t_ns < gt.front().t_ns || t_ns > gt.back().t_ns) return false;
  if (gt.size() == 1) {
    *out = gt.front().pose;
    return true;
  }
  // Find i with gt[i].t <= t < gt[i+1].t (i = n-2 at the very end). Monotone queries walk
  // forward from the hint (amortized O(1)); others binary-search.
  std::size_t i = hint != nullptr ? std::min(*hint, gt.size() - 2) : 0;
  if (gt[i].t_ns > t_ns || hint == nullptr) {
    auto it = std::upper_bound(gt.begin(), gt.end(), t_ns,
                               [](Timestamp t, const StampedPose& s) { return t < s.t_ns; });
    i = static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, (it - gt.begin()) - 1));
  } else {
    while (i + 2 < gt.size() && gt[i + 1].t_ns <= t_ns) ++i;
  }
  i = std::min(i, gt.size() - 2);
  if (hint != nullptr) *hint = i;
  const StampedPose& a = gt[i];
  const StampedPose& b = gt[i + 1];
  // A stamp that hits a sample needs no interpolation, whatever the gaps around it.
  if (t_ns == a.t_ns || t_ns == b.t_ns) {
    *out = t_ns == a.t_ns ? a.pose : b.pose;
    return true;
  }
  const double h = toSec(b.t_ns - a.t_ns);
  if (h > max_gap_s) return false;
  const double s = toSec(t_ns - a.t_ns) / h;
  Eigen::Vector3d p;
  if (cubic) {
    // Cubic Hermite basis with finite-difference tangents (local cubic spline, H.2).
    const double s2 = s * s;
    const double s3 = s2 * s;
    const double h00 = 2 * s3 - 3 * s2 + 1;
    const double h10 = s3 - 2 * s2 + s;
    const double h01 = -2 * s3 + 3 * s2;
    const double h11 = s3 - s2;
    p = h00 * a.pose.p + h10 * h * tangent(gt, i) + h01 * b.pose.p + h11 * h * tangent(gt, i + 1);
  } else {
    p = (1.0 - s) * a.pose.p + s * b.pose.p;
  }
  out->p = p;
  out->q = a.pose.q.slerp(s, b.pose.q).normalized();
  return true;
}

Result<Association> associate(const Trajectory& est, const io::GroundTruth& gt, double time_offset_s,
                              const AssociationOptions& options) {
  if (Status s = validateOptions(options); !s.ok()) return s;
  if (est.empty()) return Status::Error("associate: the estimated trajectory is empty");
  if (gt.poses.empty()) return Status::Error("associate: the ground truth is empty");
  const Timestamp offset_ns = fromSec(time_offset_s);
  const bool cubic = options.interpolation == "cubic";
  Association a;
  a.gt_has_rotation = gt.has_rotation;
  a.overlap_begin_ns = std::max(est.front().t_ns + offset_ns, gt.poses.front().t_ns);
  a.overlap_end_ns = std::min(est.back().t_ns + offset_ns, gt.poses.back().t_ns);
  a.est.reserve(est.size());
  a.gt.reserve(est.size());
  a.est_index.reserve(est.size());
  std::size_t hint = 0;
  for (std::size_t i = 0; i < est.size(); ++i) {
    const Timestamp t = est[i].t_ns + offset_ns;
    if (t < gt.poses.front().t_ns) {
      ++a.dropped_before;
      continue;
    }
    if (t > gt.poses.back().t_ns) {
      ++a.dropped_after;
      continue;
    }
    Pose g;
    if (!interpolatePose(gt.poses, t, cubic, options.max_gt_gap, &g, &hint)) {
      ++a.dropped_gap;
      continue;
    }
    a.est.push_back({t, est[i].pose});
    a.gt.push_back({t, g});
    a.est_index.push_back(i);
  }
  if (a.est.empty()) {
    return Status::Errorf(
        "associate: no estimate pose overlaps the ground truth (estimate {:.3f}..{:.3f} s after a {:.6f} s "
        "offset, ground truth {:.3f}..{:.3f} s)",
        toSec(est.front().t_ns + offset_ns), toSec(est.back().t_ns + offset_ns), time_offset_s,
        toSec(gt.poses.front().t_ns), toSec(gt.poses.back().t_ns));
  }
  return a;
}

}  // namespace msvio::eval
