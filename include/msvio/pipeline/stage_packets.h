#pragma once
/// @file The plain packets the estimator's stages hand each other (STYLE 3): the front-end
/// stage's result for one image, and the back-end's jobs (docs/architecture.md, "Stages and one
/// threading shell").

#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "msvio/core/time.h"
#include "msvio/frontend/feature_tracker.h"

namespace msvio {

/// One tracked feature of a keyframe image and whether its trail was in the keyframe's
/// optimization (window.selection.record_features; thesis Figs. 6.7-6.8).
struct SelectionFeature {
  int cam_id = 0;
  int64_t id = 0;
  Eigen::Vector2d px = Eigen::Vector2d::Zero();  ///< distorted pixel position [px]
  bool selected = false;
};

/// Per-keyframe timing, from the steady clock: reported, never used in a decision.
struct KeyframeTiming {
  Timestamp t_ns = 0;
  double frontend_ms = 0.0;
  double optimize_ms = 0.0;
  double marginalize_ms = 0.0;
  double total_ms = 0.0;
  int features = 0;  ///< feature trails in the optimization
  std::vector<int> features_per_camera;  ///< of them, per camera (index = cam_id; the selection, Ch. 6)
  int tracked = 0;   ///< features of the keyframe tracked from the previous frame
  double reprojection_rms_px = 0.0;
  /// Synchronized stereo matching of this keyframe (StereoMatcher, 5.1.1): wall clock [ms] and
  /// matches; 0 when off or not matched.
  double stereo_ms = 0.0;
  int stereo_matches = 0;
  /// With window.selection.record_features: the features of this keyframe's images (the clock
  /// camera's and the other cameras' of the same instant), camera then id order; else empty.
  std::vector<SelectionFeature> selection;
};

/// What a camera's front-end stage hands the back-end stage for one image it accepted.
struct FrontendResult {
  bool accepted = false;   ///< false: rejected by the input checks, the back-end never sees it
  int cam_id = 0;          ///< the camera of the image
  bool clock = true;       ///< the camera holds the keyframe clock (the master, or after a hand-over)
  Timestamp t_ns = 0;      ///< on the IMU clock [ns]
  bool dark = false;       ///< too little contrast: the tracker did not run
  double contrast = -1.0;  ///< intensity std-dev [DN]; -1: not measured (not 8-bit grey)
  int tracked = 0;         ///< features tracked from the previous frame
  bool is_keyframe = false;  ///< master camera only: the keyframe decision
  /// Master camera: keyframes only, or every tracked image when it feeds the auxiliary estimator.
  /// A secondary camera (Ch. 5): every accepted frame, for the pseudo-keyframes (no features
  /// when dark).
  FeatureFrame frame;
  /// Synchronized stereo (5.1.1): the master keyframe's features matched into the stereo camera
  /// (FeatureFrame::landmark_cam = the master), made when the second image of the instant came —
  /// on that image's result, whichever camera it is; stereo_ms: the matcher's wall clock [ms].
  std::optional<FeatureFrame> stereo;
  double stereo_ms = 0.0;
  KeyframeTiming timing;
  std::chrono::steady_clock::time_point t0;  ///< when the front-end began the image
};

/// Work for the back-end's job runner: a keyframe, or a reset requested by the back-end's
/// bookkeeping (which runs in stream order, so these carry the time they were decided at).
struct BackendJob {
  enum class Kind { kKeyframe, kImuGap, kVisualOutage, kPrimaryRestart } kind = Kind::kKeyframe;
  FeatureFrame frame;
  /// Secondary cameras' pseudo-keyframes completed before this keyframe (Ch. 5, 5.3.2): at this
  /// keyframe's time or at earlier ones (then added to those window keyframes).
  std::vector<FeatureFrame> secondary;
  KeyframeTiming timing;
  std::chrono::steady_clock::time_point t0;
  Timestamp t_ns = 0;
  std::string why;
  int segment = -1;  ///< kVisualOutage: the segment it was detected in
};

}  // namespace msvio
