#pragma once
/// @file Which policy picks the trails of each window optimization (config section
/// `estimator.window.selection`; the policies live in the `selection` module, selection/).
///
/// The budget is SlidingWindowOptions::max_features — the one number the window enforces — so a
/// policy never has a second, disagreeing budget. The default, `longest`, is the window's own
/// LongestTrailsFirst (trail_selector.h), bit for bit what it was before policies existed.

#include <array>
#include <string>

#include "msvio/core/params.h"
#include "msvio/core/status.h"

namespace msvio {

/// Trail-selection policy (thesis 3.5.2, 5.3.3, Ch. 6).
enum class TrailSelectionStrategy {
  kLongest,          ///< the longest trails first (3.5.2; LongestTrailsFirst)
  kInformationGain,  ///< greedy maximization of the predicted information f(G) (6.7, Alg. 1)
  kEvenSplit,        ///< the budget split evenly across cameras, max-min-angle spread inside one (5.3.3, 6.3)
  kRandom,           ///< uniformly at random (seeded: deterministic)
};
constexpr std::array<EnumName<TrailSelectionStrategy>, 4> enumNames(TrailSelectionStrategy) {
  return {{{TrailSelectionStrategy::kLongest, "longest"},
           {TrailSelectionStrategy::kInformationGain, "information_gain"},
           {TrailSelectionStrategy::kEvenSplit, "even_split"},
           {TrailSelectionStrategy::kRandom, "random"}}};
}

/// Which states of the upcoming window the information gain scores.
enum class InformationStates {
  kPosition,  ///< the positions p_1..p_n only: the thesis' objective (6.7, 6.15-6.21)
  kPose,      ///< positions and attitudes (p_k, θ_k), θ_k the body-frame rotation error q ⊗ Exp(θ)
};
constexpr std::array<EnumName<InformationStates>, 2> enumNames(InformationStates) {
  return {{{InformationStates::kPosition, "position"}, {InformationStates::kPose, "pose"}}};
}

struct TrailSelectionOptions {
  TrailSelectionStrategy strategy = TrailSelectionStrategy::kLongest;
  /// Future keyframes n over which the information gain is predicted (6.1: the positions
  /// p_1..p_n of the upcoming window) [-].
  int horizon_keyframes = 5;
  /// Time between two predicted keyframes [s]; 0: the mean spacing of the window's keyframes.
  /// The thesis spreads n = window size poses over 3 s (6.4) of ground-truth future; extrapolated
  /// at constant velocity, a 0.5 s horizon (5 × 0.1 s) measured best on the room flights (3 s:
  /// +33 % ATE at budget 20; docs/selection.md).
  double keyframe_spacing_s = 0.1;
  /// information_gain: the newest N keyframes of the current window are scored too, each with the
  /// trail's actual observations at the window's estimated poses, before the predicted ones. The
  /// selection decides which trails enter this optimization, whose information about the window
  /// comes from the observations the trails already have; the thesis' 6.1 objective scores only
  /// the coming window (it chooses what to track next). 0: the thesis' objective [-].
  int window_keyframes = 10;
  /// σ_imu of the IMU information approximation M_imu = I / σ_imu² (6.3) [m].
  double sigma_imu_m = 0.1;
  /// information_gain: the states the objective scores. position: the thesis' (6.7) over the
  /// positions; pose: also each future keyframe's attitude, with the rotation Jacobians of the
  /// predicted bearings and a prior I / sigma_imu_rad² on each attitude (docs/selection.md).
  InformationStates information_states = InformationStates::kPosition;
  /// information_gain with information_states = pose: σ of the IMU attitude prior of each future
  /// keyframe, M_imu's rotation blocks I / σ² [rad].
  double sigma_imu_rad = 0.01;
  /// true: each predicted observation is weighted by 1 / (σ_θ d)², σ_θ = pixel noise / focal
  /// length, d the predicted distance — the information of a bearing with pixel noise; false: the
  /// thesis' unweighted linear model (6.20), in which a far landmark counts as much as a near one.
  bool weight_by_distance = true;
  /// Keep the trails chosen for the previous optimization that are still candidates (the set H of
  /// 6.1) and choose only the rest of the budget (G ⊂ F, |G ∪ H| ≤ L); false: choose all anew.
  /// Applies to information_gain, even_split and random.
  bool keep_selected = true;
  /// information_gain: lazy greedy (the objective is submodular, so a stale gain bounds the fresh
  /// one) instead of Alg. 1's full rescan per pick; both choose the same trails.
  bool lazy = true;
  /// information_gain: the feature-quality weights p_l of (6.7) from the front-end's Shi-Tomasi
  /// score (6.6: p_l, the probability that the trail is tracked on, taken as correlated with the
  /// corner score): p_l = q_l / max q over the same camera's candidates, q_l the trail's mean
  /// score (TrailCandidate::quality); a trail without a score gets 1. false: p_l = 1 (the 6.3
  /// assumption).
  bool quality_weights = false;
  /// Report, per keyframe, every tracked feature of the keyframe's images with whether its trail
  /// was in the optimization (KeyframeTiming::selection; `msvio run --selection-features` writes
  /// selection.csv, drawn by `msvio eval` as in Figs. 6.7-6.8). Any strategy.
  bool record_features = false;
  int seed = 1;  ///< random and even_split: seed of the deterministic generator [-]
  /// information_gain: a TUM file (`t x y z qx qy qz qw`, t in s) of the planned body (IMU) poses
  /// T_wb in a gravity-aligned world frame — the future poses of the selection instead of the
  /// constant-velocity extrapolation (6.1.3; a planner's reference, or as in the thesis' 6.4 a
  /// ground truth). At each selection it is aligned to the window by yaw and position at the newest
  /// keyframe (4-DOF, 6.4) and interpolated at the predicted keyframe times; times it does not
  /// cover fall back to constant velocity. Empty: none. `msvio run --reference FILE` sets it.
  std::string reference_file;

  template <class V>
  void visitFields(V& v) {
    v("strategy", strategy,
      "trail selection: longest (3.5.2), information_gain (Ch. 6), even_split (5.3.3), random");
    v("horizon_keyframes", horizon_keyframes, "[-] predicted future keyframes of the information gain (6.1)",
      Constraint::range(1, 100));
    v("keyframe_spacing_s", keyframe_spacing_s,
      "[s] time between predicted keyframes; 0 = mean spacing of the window's keyframes",
      Constraint::range(0.0, 10.0));
    v("window_keyframes", window_keyframes,
      "[-] information_gain: newest keyframes of the current window scored with the trails' actual "
      "observations, besides the predicted ones; 0 = the coming window only (6.1)",
      Constraint::range(0, 100));
    v("sigma_imu_m", sigma_imu_m, "[m] sigma_imu of the IMU information M_imu = I / sigma_imu^2 (6.3)",
      Constraint::positive());
    v("information_states", information_states,
      "information_gain: states scored: position (6.7) or pose (positions and attitudes)");
    v("sigma_imu_rad", sigma_imu_rad,
      "[rad] information_states pose: sigma of the attitude prior I / sigma^2 of each future keyframe",
      Constraint::positive());
    v("weight_by_distance", weight_by_distance,
      "[bool] weight predicted observations by 1/(sigma_theta * distance)^2; false = unweighted (6.20)");
    v("keep_selected", keep_selected,
      "[bool] keep the previous optimization's trails that are still candidates (H of 6.1), choose the rest");
    v("lazy", lazy, "[bool] information_gain: lazy greedy (same result as Alg. 1, fewer evaluations)");
    v("quality_weights", quality_weights,
      "[bool] information_gain: p_l = Shi-Tomasi score / the camera's largest (6.7); false = p_l = 1 (6.3)");
    v("record_features", record_features,
      "[bool] report each keyframe's features with whether they were optimized (msvio run "
      "--selection-features: selection.csv)");
    v("seed", seed, "[-] seed of random / even_split", Constraint::nonNegative());
    v("reference_file", reference_file,
      "information_gain: TUM file of the planned body poses (future poses of the selection, aligned by yaw "
      "and position at the newest keyframe); empty = constant-velocity extrapolation");
  }
};

}  // namespace msvio
