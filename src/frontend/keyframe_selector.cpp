// Keyframe selection (thesis 3.1.2, Fig. 3.2); see keyframe_selector.h.

#include "msvio/frontend/keyframe_selector.h"

#include <algorithm>
#include <cmath>

namespace msvio {

const char* toString(KeyframeReason r) {
  switch (r) {
    case KeyframeReason::kNone: return "none";
    case KeyframeReason::kFirst: return "first";
    case KeyframeReason::kTime: return "time";
    case KeyframeReason::kParallax: return "parallax";
    case KeyframeReason::kLowTracks: return "low_tracks";
  }
  return "unknown";
}

Result<KeyframeSelector> KeyframeSelector::create(const KeyframeOptions& options, double focal_px) {
  if (Status s = validateOptions(options); !s.ok()) return s.withContext("keyframe options");
  if (!(focal_px > 0.0)) return Status::Errorf("keyframe selector: focal length must be > 0, got {}", focal_px);
  return KeyframeSelector(options, focal_px);
}

void KeyframeSelector::reset() {
  have_kf_ = false;
  have_frame_ = false;
  kf_points_.clear();
}

void KeyframeSelector::makeKeyframe(const FeatureFrame& frame) {
  const Timestamp delta = fromSec(1.0 / opts_.target_rate_hz);
  // Follow the schedule; restart it when this keyframe is more than half an interval late
  // (a gap, or an early trigger that moved the phase), so keyframes never come in a burst.
  next_target_t_ = have_kf_ ? next_target_t_ + delta : frame.t_ns + delta;
  if (next_target_t_ < frame.t_ns + delta / 2) next_target_t_ = frame.t_ns + delta;
  have_kf_ = true;
  last_kf_t_ = frame.t_ns;
  kf_points_.clear();
  for (const FeatureObservation& f : frame.features) kf_points_.emplace_back(f.id, f.xn);
  std::sort(kf_points_.begin(), kf_points_.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
}

Result<KeyframeDecision> KeyframeSelector::decide(const FeatureFrame& frame,
                                                  const std::optional<Eigen::Matrix3d>& R_ckf_c) {
  if (have_frame_ && frame.t_ns <= last_frame_t_) {
    return Status::Errorf("keyframe selector: frame time {} ns is not after the previous {} ns", frame.t_ns,
                          last_frame_t_);
  }
  if (have_frame_) frame_period_ns_ = frame.t_ns - last_frame_t_;
  have_frame_ = true;
  last_frame_t_ = frame.t_ns;

  KeyframeDecision d;
  if (!have_kf_) {
    d.is_keyframe = true;
    d.reason = KeyframeReason::kFirst;
    d.shared_features = static_cast<int>(frame.features.size());
    makeKeyframe(frame);
    return d;
  }

  // Shared features and their parallax against the last keyframe.
  parallax_.clear();
  for (const FeatureObservation& f : frame.features) {
    const auto it = std::lower_bound(kf_points_.begin(), kf_points_.end(), f.id,
                                     [](const auto& a, int64_t id) { return a.first < id; });
    if (it == kf_points_.end() || it->first != f.id) continue;
    Eigen::Vector2d x = f.xn;
    if (R_ckf_c) {
      const Eigen::Vector3d v = *R_ckf_c * Eigen::Vector3d(f.xn.x(), f.xn.y(), 1.0);
      if (v.z() > 1e-6) x = v.head<2>() / v.z();
    }
    parallax_.push_back((x - it->second).norm() * focal_px_);
  }
  d.shared_features = static_cast<int>(parallax_.size());
  if (!parallax_.empty()) {
    const size_t mid = parallax_.size() / 2;
    std::nth_element(parallax_.begin(), parallax_.begin() + mid, parallax_.end());
    d.median_parallax_px = parallax_[mid];
  }

  const Timestamp half_period = frame_period_ns_ / 2;
  const Timestamp delta = fromSec(1.0 / opts_.target_rate_hz);
  if (frame.t_ns >= next_target_t_ - half_period) {
    d.reason = KeyframeReason::kTime;
  } else if (static_cast<double>(frame.t_ns - last_kf_t_) >= opts_.min_interval_fraction * static_cast<double>(delta)) {
    const bool low_ratio =
        opts_.min_tracked_ratio > 0.0 && !kf_points_.empty() &&
        static_cast<double>(d.shared_features) < opts_.min_tracked_ratio * static_cast<double>(kf_points_.size());
    const bool low_count = opts_.min_tracked > 0 && d.shared_features < opts_.min_tracked;
    if (low_ratio || low_count) {
      d.reason = KeyframeReason::kLowTracks;
    } else if (opts_.parallax_trigger_px > 0.0 && d.shared_features > 0 &&
               d.median_parallax_px >= opts_.parallax_trigger_px) {
      d.reason = KeyframeReason::kParallax;
    }
  }
  d.is_keyframe = d.reason != KeyframeReason::kNone;
  if (d.is_keyframe) makeKeyframe(frame);
  return d;
}

}  // namespace msvio
