#include "msvio/eval/metrics.h"

#include <algorithm>
#include <cmath>

#include "msvio/core/so3.h"

namespace msvio::eval {
namespace {
constexpr double kRadToDeg = 180.0 / M_PI;
}  // namespace

std::vector<double> cumulativePathLength(const Trajectory& traj) {
  std::vector<double> d(traj.size(), 0.0);
  for (std::size_t i = 1; i < traj.size(); ++i) d[i] = d[i - 1] + (traj[i].pose.p - traj[i - 1].pose.p).norm();
  return d;
}

double rotationAngle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  // |Log| via atan2 is exact near 0, where arccos((tr − 1)/2) of (H.14) loses half the digits.
  return logQuat(Eigen::Quaterniond(a.conjugate() * b)).norm();
}

AteResult computeAte(const Trajectory& aligned, const Trajectory& gt, bool gt_has_rotation) {
  AteResult r;
  r.has_rotation = gt_has_rotation;
  const std::size_t n = std::min(aligned.size(), gt.size());
  std::vector<double> et(n), scratch;
  for (std::size_t i = 0; i < n; ++i) et[i] = (aligned[i].pose.p - gt[i].pose.p).norm();
  r.translation = computeStats(et, &scratch);
  if (gt_has_rotation) {
    for (std::size_t i = 0; i < n; ++i) et[i] = rotationAngle(gt[i].pose.q, aligned[i].pose.q) * kRadToDeg;
    r.rotation = computeStats(et, &scratch);
  }
  return r;
}

DriftResult computeDrift(const Trajectory& aligned, const Trajectory& gt) {
  DriftResult d;
  if (aligned.empty() || gt.empty()) return d;
  d.final_error = aligned.back().pose.p - gt.back().pose.p;
  d.final_drift = d.final_error.norm();
  d.gt_path_length = cumulativePathLength(gt).back();
  d.est_path_length = cumulativePathLength(aligned).back();
  d.drift_percent = d.gt_path_length > 0 ? 100.0 * d.final_drift / d.gt_path_length : 0.0;
  return d;
}

std::vector<std::pair<double, double>> rpeLengths(const RpeOptions& options, double gt_path_length) {
  std::vector<std::pair<double, double>> out;
  if (!options.lengths.empty()) {
    for (double d : options.lengths) out.emplace_back(d, gt_path_length > 0 ? d / gt_path_length : 0.0);
  } else {
    for (double f : options.length_fractions) out.emplace_back(f * gt_path_length, f);
  }
  return out;
}

Result<std::vector<RpeSegment>> computeRpe(const Trajectory& aligned, const Trajectory& gt, bool gt_has_rotation,
                                           const RpeOptions& options) {
  if (Status s = validateOptions(options); !s.ok()) return s;
  if (aligned.size() != gt.size()) return Status::Error("RPE: estimate and ground truth differ in length");
  const std::vector<double> dist = cumulativePathLength(gt);
  const double total = dist.empty() ? 0.0 : dist.back();
  std::vector<RpeSegment> out;
  std::vector<double> et, ep, er, erm, scratch;
  const std::size_t n = gt.size();
  const auto stride = static_cast<std::size_t>(options.stride);
  for (const auto& [d, fraction] : rpeLengths(options, total)) {
    RpeSegment seg;
    seg.length = d;
    seg.fraction = fraction;
    et.clear();
    ep.clear();
    er.clear();
    erm.clear();
    if (d > 0.0) {
      std::size_t j = 0;
      for (std::size_t i = 0; i < n; i += stride) {
        // dist is non-decreasing, so the end index j only moves forward (O(n) per length).
        j = std::max(j, i);
        while (j < n && dist[j] < dist[i] + d) ++j;
        if (j == n) break;  // later starts cannot reach d either
        double terr = 0.0;
        if (gt_has_rotation) {
          const Pose rel_gt = gt[i].pose.inverse() * gt[j].pose;
          const Pose rel_est = aligned[i].pose.inverse() * aligned[j].pose;
          const Pose E = rel_gt.inverse() * rel_est;
          terr = E.p.norm();
          const double rdeg = logQuat(E.q).norm() * kRadToDeg;
          er.push_back(rdeg);
          erm.push_back(rdeg / d);
        } else {
          terr = ((aligned[j].pose.p - aligned[i].pose.p) - (gt[j].pose.p - gt[i].pose.p)).norm();
        }
        et.push_back(terr);
        ep.push_back(100.0 * terr / d);
      }
    }
    seg.pairs = et.size();
    seg.translation = computeStats(et, &scratch);
    seg.translation_percent = computeStats(ep, &scratch);
    seg.rotation = computeStats(er, &scratch);
    seg.rotation_per_m = computeStats(erm, &scratch);
    out.push_back(seg);
  }
  return out;
}

}  // namespace msvio::eval
