#pragma once
/// @file The trail-selection policies behind the window's TrailSelector seam
/// (backend/trail_selector.h), and the factory that builds the configured one.
///
/// Every policy except `longest` keeps, when TrailSelectionOptions::keep_selected, the trails of the
/// previous optimization that are still candidates (H of 6.1) and chooses the rest of the budget
/// L = max_features among the others (F): |G ∪ H| ≤ L (6.1). A policy holds that memory, so each
/// window (a re-initialization makes a new one) gets its own instance.
///  - InformationGainSelector: f(G) of (6.7) over the predicted upcoming window (information_gain.h,
///    motion_prediction.h), greedy or lazy greedy (logdet_greedy.h). Candidates are ranked longest
///    first before the greedy, so equal gains (e.g. trails predicted to leave the view, Λ = 0) go
///    to the longer trail. Feature quality p_l (6.7) is 1 for every trail (the thesis' 6.3
///    assumption) unless TrailSelectionOptions::quality_weights (qualityWeights).
///  - EvenSplitSelector, RandomSelector: baselines.h.

#include <memory>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "msvio/backend/sliding_window_options.h"
#include "msvio/backend/trail_selector.h"
#include "msvio/selection/logdet_greedy.h"
#include "msvio/selection/motion_prediction.h"
#include "msvio/sensors/calibration.h"

namespace msvio::selection {

/// Diagnostics of the last selection.
struct SelectionStats {
  int kept = 0;          ///< |H|
  int chosen = 0;        ///< |G|
  double value = 0.0;    ///< f(G ∪ H) (information_gain only)
  long evaluations = 0;  ///< gain evaluations (information_gain only)
};

/// The feature-quality weights p_l of (6.7), one per candidate: with from_score, the candidate's
/// Shi-Tomasi score (TrailCandidate::quality) divided by the largest among the candidates of its
/// camera, in (0, 1]; a candidate without a score (quality ≤ 0 or not finite), and every candidate
/// without from_score, gets 1.
std::vector<double> qualityWeights(const std::vector<TrailCandidate>& candidates, bool from_score);

/// The shared part: H bookkeeping, the final ordered list (candidate order).
class KeepingTrailSelector : public TrailSelector {
 public:
  KeepingTrailSelector(const SlidingWindowOptions& options, std::vector<CameraCalibration> cameras);
  std::vector<size_t> select(const SlidingWindow& window, const std::vector<TrailCandidate>& candidates,
                             int max_features) final;
  const SelectionStats& lastStats() const { return stats_; }

 protected:
  /// The new trails: at most `count` indices with kept[i] == 0.
  virtual std::vector<size_t> choose(const SlidingWindow& window,
                                     const std::vector<TrailCandidate>& candidates,
                                     const std::vector<char>& kept, int count) = 0;
  /// Camera `cam` as the prediction sees it, with the window's current extrinsic estimate.
  PredictionCamera predictionCamera(const SlidingWindow& window, int cam) const;
  /// Unit bearing of candidate c in its camera at the newest keyframe.
  Eigen::Vector3d newestBearing(const SlidingWindow& window, const TrailCandidate& c) const;

  TrailSelectionOptions options_;
  double pixel_noise_px_ = 1.0;
  double min_depth_m_ = 0.1;
  std::vector<CameraCalibration> cameras_;
  SelectionStats stats_;

 private:
  std::set<std::pair<int, int64_t>> previous_;
};

class InformationGainSelector final : public KeepingTrailSelector {
 public:
  /// predictor: the future poses; null = ConstantVelocityPredictor.
  InformationGainSelector(const SlidingWindowOptions& options, std::vector<CameraCalibration> cameras,
                          std::shared_ptr<const MotionPredictor> predictor = nullptr);

  /// The predicted future keyframe times: n = horizon_keyframes after the newest keyframe.
  std::vector<Timestamp> horizonTimes(const SlidingWindow& window) const;

 protected:
  std::vector<size_t> choose(const SlidingWindow& window, const std::vector<TrailCandidate>& candidates,
                             const std::vector<char>& kept, int count) override;

 private:
  std::shared_ptr<const MotionPredictor> predictor_;
  std::vector<TrailInformation> info_;  // buffers reused between selections
};

class EvenSplitSelector final : public KeepingTrailSelector {
 public:
  EvenSplitSelector(const SlidingWindowOptions& options, std::vector<CameraCalibration> cameras);

 protected:
  std::vector<size_t> choose(const SlidingWindow& window, const std::vector<TrailCandidate>& candidates,
                             const std::vector<char>& kept, int count) override;

 private:
  std::mt19937_64 rng_;
};

class RandomSelector final : public KeepingTrailSelector {
 public:
  RandomSelector(const SlidingWindowOptions& options, std::vector<CameraCalibration> cameras);

 protected:
  std::vector<size_t> choose(const SlidingWindow& window, const std::vector<TrailCandidate>& candidates,
                             const std::vector<char>& kept, int count) override;

 private:
  std::mt19937_64 rng_;
};

/// The policy options.selection.strategy names (LongestTrailsFirst for `longest`); cameras: the
/// window's (intrinsics for the field-of-view test); predictor: future poses for information_gain
/// (null = constant velocity).
std::unique_ptr<TrailSelector> makeTrailSelector(const SlidingWindowOptions& options,
                                                 std::vector<CameraCalibration> cameras,
                                                 std::shared_ptr<const MotionPredictor> predictor = nullptr);

}  // namespace msvio::selection
