#pragma once
/// @file Which feature trails enter a window optimization (SlidingWindow::setTrailSelector).
///
/// Before each optimization the window lists its candidate trails — observed by at least
/// min_feature_keyframes keyframes and with a landmark estimate (triangulated if needed) — and a
/// TrailSelector picks at most max_features of them (3.5.2). The default keeps the longest trails
/// (LongestTrailsFirst); a feature-selection policy (thesis Ch. 6, e.g. by information gain) is
/// one more implementation of this interface, installed with one setTrailSelector call.
///
/// Only the selected trails are optimized, outlier-checked and later marginalized into the prior
/// (sliding_window.h); the others wait in the window and may be selected in a later optimization.

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace msvio {

class SlidingWindow;

/// One candidate trail.
struct TrailCandidate {
  int cam_id = 0;
  int64_t feature_id = 0;
  /// Window indices (0 = oldest keyframe) of the keyframes observing it, oldest first; the first
  /// is the anchor. Never fewer than SlidingWindowOptions::min_feature_keyframes.
  std::vector<int> observers;
  Eigen::Vector3d p_w = Eigen::Vector3d::Zero();  ///< landmark estimate, world frame [m]
  /// Mean Shi-Tomasi score of the trail's observations (WindowObservation::quality) [-]; 0: unknown.
  double quality = 0.0;
};

class TrailSelector {
 public:
  virtual ~TrailSelector() = default;
  /// Chooses the trails of the next optimization: indices into `candidates` (distinct, at most
  /// `max_features`), in the order the trails enter the problem (which fixes the solver's
  /// elimination order, hence the last bits of its solution). `candidates` are ordered by
  /// (cam_id, feature_id); `window` gives the keyframe states (SlidingWindow::state).
  virtual std::vector<size_t> select(const SlidingWindow& window,
                                     const std::vector<TrailCandidate>& candidates, int max_features) = 0;
};

/// The default policy: the longest trails first (the most constraints per landmark), ties in
/// candidate order — deterministic.
class LongestTrailsFirst final : public TrailSelector {
 public:
  std::vector<size_t> select(const SlidingWindow& window, const std::vector<TrailCandidate>& candidates,
                             int max_features) override;
};

}  // namespace msvio
