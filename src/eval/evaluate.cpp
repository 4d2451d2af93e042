#include "msvio/eval/evaluate.h"

#include <cmath>

#include <fmt/format.h>

#include "msvio/core/so3.h"

namespace msvio::eval {
namespace {
constexpr double kRadToDeg = 180.0 / M_PI;
}  // namespace

Result<EvaluationResult> evaluateTrajectory(const Trajectory& est, const io::GroundTruth& gt,
                                            const io::CovarianceSeries* covariances, const EvalOptions& options) {
  if (Status s = validateOptions(options); !s.ok()) return s;
  EvaluationResult r;
  r.options = options;
  r.gt_format = gt.format;
  r.est_poses = est.size();
  r.gt_poses = gt.poses.size();

  // 1. Time offset (H.1).
  r.time_offset = options.time_offset.offset;
  if (options.time_offset.mode == "estimate") {
    TimeOffsetOptions to = options.time_offset;
    if (to.signal == "angular_speed" && !gt.has_rotation) {
      to.signal = "linear_speed";
      r.notes.push_back("ground truth has no orientation: time offset estimated from linear speed");
    }
    Result<TimeOffsetEstimate> e = estimateTimeOffset(est, gt.poses, to);
    if (!e.ok()) return e.status().withContext("time-offset estimation");
    r.time_offset = e->offset;
    r.time_offset_estimate = *e;
  }

  // 2. Interpolation over the overlap (H.2).
  Result<Association> assoc = associate(est, gt, r.time_offset, options.association);
  if (!assoc.ok()) return assoc.status();
  r.association = std::move(assoc).value();
  const Association& a = r.association;

  // 3. Alignment (H.3).
  Result<Alignment> al = computeAlignment(a.est, a.gt, a.gt_has_rotation, options.alignment);
  if (!al.ok()) return al.status().withContext("alignment");
  r.alignment = *al;
  r.aligned.resize(a.est.size());
  for (std::size_t i = 0; i < a.est.size(); ++i) r.aligned[i] = {a.est[i].t_ns, r.alignment.apply(a.est[i].pose)};

  // 4. Metrics (H.4).
  r.ate = computeAte(r.aligned, a.gt, a.gt_has_rotation);
  r.drift = computeDrift(r.aligned, a.gt);
  Result<std::vector<RpeSegment>> rpe = computeRpe(r.aligned, a.gt, a.gt_has_rotation, options.rpe);
  if (!rpe.ok()) return rpe.status();
  r.rpe = std::move(rpe).value();

  // Per-pose series for plots and the JSON dump.
  const std::size_t n = a.gt.size();
  PoseErrorSeries& s = r.series;
  s.t.resize(n);
  s.position_error.resize(n);
  s.position_error_norm.resize(n);
  if (a.gt_has_rotation) {
    s.rotation_error.resize(n);
    s.euler_error.resize(n);
  }
  for (std::size_t i = 0; i < n; ++i) {
    s.t[i] = toSec(a.gt[i].t_ns - a.gt.front().t_ns);
    s.position_error[i] = r.aligned[i].pose.p - a.gt[i].pose.p;
    s.position_error_norm[i] = s.position_error[i].norm();
    if (a.gt_has_rotation) {
      s.rotation_error[i] = rotationAngle(a.gt[i].pose.q, r.aligned[i].pose.q) * kRadToDeg;
      const Eigen::Vector3d ea = eulerZyx(r.aligned[i].pose.R());
      const Eigen::Vector3d eg = eulerZyx(a.gt[i].pose.R());
      for (int k = 0; k < 3; ++k) s.euler_error[i](k) = wrapAngle(ea(k) - eg(k)) * kRadToDeg;
    }
  }

  // 5. Covariance alignment and NEES (H.5).
  if (covariances != nullptr && !covariances->empty()) {
    std::vector<Timestamp> stamps(est.size());
    for (std::size_t i = 0; i < est.size(); ++i) stamps[i] = est[i].t_ns;
    Result<ConsistencyResult> c =
        computeConsistency(a, r.aligned, stamps, *covariances, r.alignment, options.consistency);
    if (!c.ok()) return c.status();
    r.consistency = std::move(c).value();
    if (r.consistency->unmatched > 0) {
      r.notes.push_back(fmt::format("{} associated poses have no covariance row with the same stamp",
                                    r.consistency->unmatched));
    }
  }
  if (a.dropped_before + a.dropped_after + a.dropped_gap > 0) {
    r.notes.push_back(fmt::format(
        "{} estimate poses outside the ground truth were dropped ({} before, {} after, {} in gaps > {} s)",
        a.dropped_before + a.dropped_after + a.dropped_gap, a.dropped_before, a.dropped_after, a.dropped_gap,
        options.association.max_gt_gap));
  }
  return r;
}

}  // namespace msvio::eval
