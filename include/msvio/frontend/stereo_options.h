#pragma once
/// @file Options of synchronized stereo left→right matching (thesis 5.1.1, issue 13): config
/// section `estimator.multicamera.stereo`. Plain data without OpenCV, so that the multi-camera
/// options (pseudo_keyframes.h) can hold it.

#include "msvio/core/params.h"

namespace msvio {

/// Config section `estimator.multicamera.stereo` (docs/multicamera.md, "Stereo matching").
struct StereoMatcherOptions {
  /// Match the master camera's keyframe features into `camera`'s synchronized frame; the matches
  /// are observations of the master's landmarks (same id) by that camera at the same keyframe.
  bool enabled = false;
  int camera = 1;  ///< the secondary camera matched into (must overlap the master's view) [-]
  /// Keep the secondary camera's own tracks (its own landmarks) besides the matches; false: the
  /// secondary camera contributes the stereo matches only.
  bool keep_secondary_tracks = true;
  int window_px = 15;       ///< LK window side [px] (odd)
  int pyramid_levels = 3;   ///< LK pyramid levels above the base image [-]
  int max_iterations = 30;  ///< LK iterations per level [-]
  /// Depth of the initial guess when a feature's depth is unknown: the left ray at this depth is
  /// projected into the right camera [m].
  double nominal_depth_m = 3.0;
  double max_fb_error_px = 0.5;  ///< forward-backward check: right→left must return within this [px]
  /// Distance of the match from the epipolar line of the left ray (E = [t]× R of T_rl on the
  /// undistorted normalized plane), scaled by the right camera's fx [px].
  double epipolar_threshold_px = 1.5;
  /// Matches whose two rays meet nearer than this (or behind a camera) are rejected [m].
  double min_depth_m = 0.1;

  template <class V>
  void visitFields(V& v) {
    v("enabled", enabled, "[bool] match the master's keyframe features into the stereo camera (5.1.1)");
    v("camera", camera, "[-] the secondary camera matched into (overlapping the master)",
      Constraint::range(0, 15));
    v("keep_secondary_tracks", keep_secondary_tracks,
      "[bool] the stereo camera's own tracks stay landmarks of their own besides the matches");
    v("window_px", window_px, "[px] LK window side (odd)", Constraint::range(5, 63));
    v("pyramid_levels", pyramid_levels, "[-] LK pyramid levels above the base image",
      Constraint::range(0, 6));
    v("max_iterations", max_iterations, "[-] LK iterations per level", Constraint::range(1, 100));
    v("nominal_depth_m", nominal_depth_m,
      "[m] depth of the initial guess when the feature's depth is unknown", Constraint::positive());
    v("max_fb_error_px", max_fb_error_px, "[px] forward-backward check threshold", Constraint::positive());
    v("epipolar_threshold_px", epipolar_threshold_px, "[px] largest distance from the epipolar line",
      Constraint::positive());
    v("min_depth_m", min_depth_m, "[m] matches whose rays meet nearer (or behind a camera) are rejected",
      Constraint::positive());
  }
};

}  // namespace msvio
