#pragma once
/// @file Keyframe selection (thesis 3.1.2, Fig. 3.2): hold the keyframe rate near the
/// optimization rate, with two optional early triggers (parallax, lost tracks).
///
/// Time rule (Fig. 3.2). Keyframe times follow a schedule t*_{j+1} = t*_j + Δ, Δ = 1 / rate.
/// A frame becomes a keyframe if it is the frame closest to the scheduled time, i.e. if
/// t ≥ t* - T/2 with T the camera frame period (estimated from the last frame interval): the
/// next frame, at t + T, would be farther from t*. Following the schedule rather than "Δ after
/// the last keyframe" makes the long-run rate exact when Δ is not a multiple of T (25 Hz camera,
/// 10 Hz keyframes: intervals alternate 2 and 3 frames). After a gap the schedule restarts.
///
/// Early triggers (not in the thesis; docs/frontend.md): a frame at least `min_interval_fraction`
/// Δ after the last keyframe also becomes one when the median parallax of the features shared
/// with the last keyframe reaches `parallax_trigger_px`, or when fewer than
/// `min_tracked_ratio` of the last keyframe's features (or fewer than `min_tracked` features)
/// are still tracked, so that fast motion does not lose the window's constraints.

#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "msvio/core/params.h"
#include "msvio/core/status.h"
#include "msvio/frontend/feature_frame.h"

namespace msvio {

struct KeyframeOptions {
  double target_rate_hz = 10.0;         ///< [Hz] desired keyframe (= optimization) rate
  double min_interval_fraction = 0.5;   ///< [-] early triggers wait at least this fraction of 1/rate
  double parallax_trigger_px = 30.0;    ///< [px] median parallax trigger; 0 disables
  double min_tracked_ratio = 0.5;       ///< [-] shared-feature fraction trigger; 0 disables
  int min_tracked = 20;                 ///< [-] shared-feature count trigger; 0 disables

  template <class V>
  void visitFields(V& v) {
    v("target_rate_hz", target_rate_hz, "[Hz] keyframe rate to hold (Fig. 3.2)", Constraint::positive());
    v("min_interval_fraction", min_interval_fraction, "[-] earliest early keyframe, fraction of 1/rate",
      Constraint::range(0.0, 1.0));
    v("parallax_trigger_px", parallax_trigger_px, "[px] median parallax that triggers a keyframe (0 = off)",
      Constraint::nonNegative());
    v("min_tracked_ratio", min_tracked_ratio, "[-] tracked fraction below which a keyframe is made (0 = off)",
      Constraint::range(0.0, 1.0));
    v("min_tracked", min_tracked, "[-] tracked count below which a keyframe is made (0 = off)",
      Constraint::nonNegative());
  }
};

enum class KeyframeReason { kNone, kFirst, kTime, kParallax, kLowTracks };

const char* toString(KeyframeReason r);

struct KeyframeDecision {
  bool is_keyframe = false;
  KeyframeReason reason = KeyframeReason::kNone;
  int shared_features = 0;  ///< features also in the last keyframe
  double median_parallax_px = 0.0;  ///< of the shared features [px]
};

class KeyframeSelector {
 public:
  /// `focal_px` converts normalized-plane parallax into pixels.
  static Result<KeyframeSelector> create(const KeyframeOptions& options, double focal_px);

  /// Decides for one frame (frames in increasing time). `R_ckf_c` (optional) = rotation from the
  /// current camera frame into the last keyframe's: removes rotation from the parallax.
  /// Fails on a time stamp not after the previous frame's.
  Result<KeyframeDecision> decide(const FeatureFrame& frame,
                                  const std::optional<Eigen::Matrix3d>& R_ckf_c = std::nullopt);

  void reset();

 private:
  KeyframeSelector(const KeyframeOptions& o, double focal_px) : opts_(o), focal_px_(focal_px) {}
  void makeKeyframe(const FeatureFrame& frame);

  KeyframeOptions opts_;
  double focal_px_ = 1.0;
  bool have_kf_ = false;
  bool have_frame_ = false;
  Timestamp last_frame_t_ = 0;
  Timestamp last_kf_t_ = 0;
  Timestamp next_target_t_ = 0;   ///< scheduled time of the next keyframe
  Timestamp frame_period_ns_ = 0; ///< last frame interval
  std::vector<std::pair<int64_t, Eigen::Vector2d>> kf_points_;  ///< last keyframe: id → xn, by id
  std::vector<double> parallax_;  ///< scratch
};

}  // namespace msvio
