#include "msvio/selection/trail_selectors.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numeric>

#include "msvio/backend/sliding_window.h"
#include "msvio/selection/baselines.h"

namespace msvio::selection {

namespace {

/// Candidate indices, longest trails first, ties in candidate order (LongestTrailsFirst's order).
std::vector<size_t> longestFirst(const std::vector<TrailCandidate>& candidates) {
  std::vector<size_t> order(candidates.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&candidates](size_t a, size_t b) {
    return candidates[a].observers.size() > candidates[b].observers.size();
  });
  return order;
}

Pose bodyPose(const NavState& x) { return Pose(x.q, x.p); }

}  // namespace

std::vector<double> qualityWeights(const std::vector<TrailCandidate>& candidates, bool from_score) {
  std::vector<double> p(candidates.size(), 1.0);
  if (!from_score) return p;
  std::vector<double> best;  // per camera, the largest score
  for (const TrailCandidate& c : candidates) {
    if (c.cam_id < 0) continue;
    if (static_cast<size_t>(c.cam_id) >= best.size()) best.resize(static_cast<size_t>(c.cam_id) + 1, 0.0);
    if (std::isfinite(c.quality)) best[static_cast<size_t>(c.cam_id)] = std::max(best[static_cast<size_t>(c.cam_id)], c.quality);
  }
  for (size_t i = 0; i < candidates.size(); ++i) {
    const TrailCandidate& c = candidates[i];
    if (c.cam_id < 0 || !(c.quality > 0.0) || !std::isfinite(c.quality)) continue;
    p[i] = c.quality / best[static_cast<size_t>(c.cam_id)];
  }
  return p;
}

KeepingTrailSelector::KeepingTrailSelector(const SlidingWindowOptions& options,
                                           std::vector<CameraCalibration> cameras)
    : options_(options.selection),
      pixel_noise_px_(options.pixel_noise_px),
      min_depth_m_(options.min_depth_m),
      cameras_(std::move(cameras)) {}

std::vector<size_t> KeepingTrailSelector::select(const SlidingWindow& window,
                                                 const std::vector<TrailCandidate>& candidates,
                                                 int max_features) {
  const size_t n = candidates.size();
  std::vector<char> kept(n, 0);
  int num_kept = 0;
  if (options_.keep_selected && !previous_.empty()) {
    // H (6.1): the previous optimization's trails that are still candidates; should the budget
    // have shrunk, the longest of them.
    for (const size_t i : longestFirst(candidates)) {
      if (num_kept < max_features && previous_.count({candidates[i].cam_id, candidates[i].feature_id}) > 0) {
        kept[i] = 1;
        ++num_kept;
      }
    }
  }
  stats_ = SelectionStats{};
  stats_.kept = num_kept;
  const std::vector<size_t> picks = choose(window, candidates, kept, max_features - num_kept);
  stats_.chosen = static_cast<int>(picks.size());
  for (const size_t i : picks) {
    assert(i < n && !kept[i]);
    kept[i] = 1;
  }
  std::vector<size_t> out;
  previous_.clear();
  for (size_t i = 0; i < n; ++i) {
    if (!kept[i]) continue;
    out.push_back(i);
    previous_.emplace(candidates[i].cam_id, candidates[i].feature_id);
  }
  return out;
}

PredictionCamera KeepingTrailSelector::predictionCamera(const SlidingWindow& window, int cam) const {
  const CameraCalibration& c = cameras_[static_cast<size_t>(cam)];
  PredictionCamera p;
  p.width = c.width;
  p.height = c.height;
  p.fx = c.fx;
  p.fy = c.fy;
  p.cx = c.cx;
  p.cy = c.cy;
  p.T_bc = window.calibration(cam).T_ic;
  p.sigma_bearing_rad = pixel_noise_px_ / c.fx;
  p.min_depth_m = min_depth_m_;
  return p;
}

Eigen::Vector3d KeepingTrailSelector::newestBearing(const SlidingWindow& window,
                                                    const TrailCandidate& c) const {
  const Pose T_wc = bodyPose(window.latest()) * window.calibration(c.cam_id).T_ic;
  const Eigen::Vector3d x = T_wc.inverse() * c.p_w;
  return x.norm() > 0.0 ? Eigen::Vector3d(x.normalized()) : Eigen::Vector3d::UnitZ();
}

InformationGainSelector::InformationGainSelector(const SlidingWindowOptions& options,
                                                 std::vector<CameraCalibration> cameras,
                                                 std::shared_ptr<const MotionPredictor> predictor)
    : KeepingTrailSelector(options, std::move(cameras)),
      predictor_(predictor ? std::move(predictor) : std::make_shared<ConstantVelocityPredictor>()) {}

std::vector<Timestamp> InformationGainSelector::horizonTimes(const SlidingWindow& window) const {
  double dt = options_.keyframe_spacing_s;
  if (!(dt > 0.0) && window.size() >= 2)
    dt = toSec(window.latest().t_ns - window.state(0).t_ns) / (window.size() - 1);
  if (!(dt > 0.0)) dt = 0.1;
  const Timestamp t0 = window.latest().t_ns;
  std::vector<Timestamp> times;
  for (int j = 1; j <= options_.horizon_keyframes; ++j) times.push_back(t0 + fromSec(j * dt));
  return times;
}

std::vector<size_t> InformationGainSelector::choose(const SlidingWindow& window,
                                                    const std::vector<TrailCandidate>& candidates,
                                                    const std::vector<char>& kept, int count) {
  // The scored keyframes, oldest first: the newest window_keyframes of the current window at their
  // estimates (actual observations), then the predicted ones (6.1.3).
  const int window_size = static_cast<int>(window.size());
  const int num_known = std::min(options_.window_keyframes, window_size);
  std::vector<Pose> poses;
  for (int i = window_size - num_known; i < window_size; ++i) poses.push_back(bodyPose(window.state(i)));
  {
    const std::vector<Pose> future = predictor_->predict(window, horizonTimes(window));
    poses.insert(poses.end(), future.begin(), future.end());
  }
  std::vector<char> observed(static_cast<size_t>(num_known));
  std::vector<PredictionCamera> cams;
  std::vector<std::vector<PredictedView>> views;  // per camera, per scored keyframe
  for (size_t c = 0; c < cameras_.size(); ++c) {
    cams.push_back(predictionCamera(window, static_cast<int>(c)));
    views.push_back(predictedViews(poses, cams.back()));
  }
  InformationOptions io;
  io.weight_by_distance = options_.weight_by_distance;
  io.low_rank_factor = false;  // the structured gain needs only the blocks F_k (logdet_greedy.h)
  io.pose = options_.information_states == InformationStates::kPose;
  const int block = io.pose ? 6 : 3;
  auto info = [&](const TrailCandidate& c) {
    if (c.cam_id < 0 || static_cast<size_t>(c.cam_id) >= cams.size()) {
      TrailInformation none;
      none.block = block;
      none.U.resize(block * static_cast<Eigen::Index>(poses.size()), 0);
      return none;
    }
    std::fill(observed.begin(), observed.end(), 0);  // empty without known keyframes: all predicted
    for (const int w : c.observers) {
      const int k = w - (window_size - num_known);
      if (k >= 0 && k < num_known) observed[static_cast<size_t>(k)] = 1;
    }
    return trailInformation(views[static_cast<size_t>(c.cam_id)], cams[static_cast<size_t>(c.cam_id)], c.p_w, io,
                            &observed);
  };
  const std::vector<double> p = qualityWeights(candidates, options_.quality_weights);
  // M = M_imu + Σ_H p_l Λ_l (6.2)-(6.4, 6.7); pose states: M_imu also over the attitudes.
  LogdetObjective objective =
      io.pose ? LogdetObjective::poses(static_cast<int>(poses.size()), options_.sigma_imu_m, options_.sigma_imu_rad)
              : LogdetObjective(3 * static_cast<int>(poses.size()), options_.sigma_imu_m);
  std::vector<size_t> order;
  for (const size_t i : longestFirst(candidates)) {
    if (kept[i]) {
      objective.add(info(candidates[i]), p[i]);
    } else {
      order.push_back(i);
    }
  }
  info_.resize(order.size());
  std::vector<double> weights(order.size());
  for (size_t j = 0; j < order.size(); ++j) {
    info_[j] = info(candidates[order[j]]);
    weights[j] = p[order[j]];
  }
  const GreedyResult r = greedySelect(objective, info_, weights, count, options_.lazy);
  stats_.value = r.value;
  stats_.evaluations = r.evaluations;
  std::vector<size_t> out;
  out.reserve(r.chosen.size());
  for (const size_t j : r.chosen) out.push_back(order[j]);
  return out;
}

EvenSplitSelector::EvenSplitSelector(const SlidingWindowOptions& options,
                                     std::vector<CameraCalibration> cameras)
    : KeepingTrailSelector(options, std::move(cameras)),
      rng_(static_cast<uint64_t>(options.selection.seed)) {}

std::vector<size_t> EvenSplitSelector::choose(const SlidingWindow& window,
                                              const std::vector<TrailCandidate>& candidates,
                                              const std::vector<char>& kept, int count) {
  std::vector<int> cam_of;
  std::vector<Eigen::Vector3d> bearing;
  cam_of.reserve(candidates.size());
  bearing.reserve(candidates.size());
  for (const TrailCandidate& c : candidates) {
    cam_of.push_back(c.cam_id);
    bearing.push_back(newestBearing(window, c));
  }
  return evenSplitSelect(cam_of, bearing, kept, count, rng_);
}

RandomSelector::RandomSelector(const SlidingWindowOptions& options, std::vector<CameraCalibration> cameras)
    : KeepingTrailSelector(options, std::move(cameras)),
      rng_(static_cast<uint64_t>(options.selection.seed)) {}

std::vector<size_t> RandomSelector::choose(const SlidingWindow& /*window*/,
                                           const std::vector<TrailCandidate>& /*candidates*/,
                                           const std::vector<char>& kept, int count) {
  return randomSelect(kept, count, rng_);
}

std::unique_ptr<TrailSelector> makeTrailSelector(const SlidingWindowOptions& options,
                                                 std::vector<CameraCalibration> cameras,
                                                 std::shared_ptr<const MotionPredictor> predictor) {
  switch (options.selection.strategy) {
    case TrailSelectionStrategy::kInformationGain:
      return std::make_unique<InformationGainSelector>(options, std::move(cameras), std::move(predictor));
    case TrailSelectionStrategy::kEvenSplit:
      return std::make_unique<EvenSplitSelector>(options, std::move(cameras));
    case TrailSelectionStrategy::kRandom:
      return std::make_unique<RandomSelector>(options, std::move(cameras));
    case TrailSelectionStrategy::kLongest:
      break;
  }
  return std::make_unique<LongestTrailsFirst>();
}

}  // namespace msvio::selection
