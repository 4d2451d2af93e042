#pragma once
/// @file Parameters of the per-camera visual front-end (thesis 3.1). Defaults suit 752x480
/// EuRoC images at 20 Hz with 150 features; docs/frontend.md explains each choice.

#include <string>

#include "msvio/core/params.h"

namespace msvio {

/// Contrast-limited adaptive histogram equalization applied before detection and tracking
/// (3.1.4). Done by cv::CLAHE.
struct ClaheOptions {
  bool enabled = true;
  double clip_limit = 3.0;  ///< [-] histogram clip limit (OpenCV's scaling, 40 = default there)
  int tile_grid = 8;        ///< [tiles] tiles per image side (tile_grid x tile_grid tiles)

  template <class V>
  void visitFields(V& v) {
    v("enabled", enabled, "[bool] equalize the image before detection and tracking");
    v("clip_limit", clip_limit, "[-] CLAHE contrast clip limit", Constraint::positive());
    v("tile_grid", tile_grid, "[tiles] CLAHE tiles per image side", Constraint::range(1, 64));
  }
};

/// Shi-Tomasi corner detection that tops the track count up to `max_features` (3.1.1).
struct DetectorOptions {
  int max_features = 150;         ///< [-] feature target per image
  double min_distance_px = 20.0;  ///< [px] minimum separation between any two features (3.1.1, 3.1.4)
  double quality_level = 0.01;    ///< [-] corners weaker than this fraction of the best are dropped
  int block_size = 3;             ///< [px] structure-tensor window of the Shi-Tomasi score
  int border_px = 8;              ///< [px] features closer than this to the image edge are dropped
  /// [-] detect only when at least this many features are missing; avoids a whole-image corner
  /// response (the largest cost of a frame) for one or two lost tracks (1 = always top up, as
  /// in the thesis). Any deficit is filled when the tracker has no features at all.
  int min_new_features = 10;

  template <class V>
  void visitFields(V& v) {
    v("max_features", max_features, "[-] feature target per image", Constraint::range(1, 100000));
    v("min_distance_px", min_distance_px, "[px] minimum separation between features",
      Constraint::nonNegative());
    v("quality_level", quality_level, "[-] Shi-Tomasi quality relative to the best corner",
      Constraint::range(1e-6, 1.0));
    v("block_size", block_size, "[px] Shi-Tomasi structure-tensor window", Constraint::range(2, 31));
    v("border_px", border_px, "[px] margin at the image edge without features", Constraint::range(0, 1000));
    v("min_new_features", min_new_features, "[-] smallest deficit that triggers detection",
      Constraint::range(1, 100000));
  }
};

/// Pyramidal Lucas-Kanade tracking (3.1.2) on pre-built pyramids (3.1.4).
struct KltOptions {
  int window_px = 15;           ///< [px] side of the square LK window (odd)
  int pyramid_levels = 3;       ///< [-] pyramid levels above the full-resolution image
  int max_iterations = 30;      ///< [-] LK iterations per level
  double epsilon = 0.01;        ///< [px] LK stops when the update is smaller than this
  double min_eig_threshold = 1e-4;  ///< [-] OpenCV's minEigThreshold: drop textureless windows
  /// Track back from the new image and drop features that do not return within
  /// `fb_threshold_px` of where they started.
  bool forward_backward_check = true;
  double fb_threshold_px = 0.5;  ///< [px]
  /// Pyramid levels of the backward pass. It starts at the feature's known previous position,
  /// so a consistent track needs no capture range; 0 costs a quarter of the forward pass.
  int fb_pyramid_levels = 0;
  /// Predict each feature's position with the gyro rotation (when given) before LK, so that
  /// fast rotations stay inside the pyramid's capture range.
  bool predict_with_rotation = true;
  /// Pyramid levels used from a predicted start; failures are retried on the full pyramid.
  int predicted_pyramid_levels = 1;

  template <class V>
  void visitFields(V& v) {
    v("window_px", window_px, "[px] LK window side (odd)", Constraint::range(5, 101));
    v("pyramid_levels", pyramid_levels, "[-] pyramid levels above full resolution", Constraint::range(0, 8));
    v("max_iterations", max_iterations, "[-] LK iterations per level", Constraint::range(1, 1000));
    v("epsilon", epsilon, "[px] LK convergence threshold", Constraint::positive());
    v("min_eig_threshold", min_eig_threshold, "[-] LK minimum spatial-gradient eigenvalue",
      Constraint::nonNegative());
    v("forward_backward_check", forward_backward_check, "[bool] track back and compare");
    v("fb_threshold_px", fb_threshold_px, "[px] forward-backward round-trip tolerance", Constraint::positive());
    v("fb_pyramid_levels", fb_pyramid_levels, "[-] pyramid levels of the backward pass", Constraint::range(0, 8));
    v("predict_with_rotation", predict_with_rotation, "[bool] gyro-predicted LK start positions");
    v("predicted_pyramid_levels", predicted_pyramid_levels, "[-] pyramid levels from a predicted start",
      Constraint::range(0, 8));
  }
};

/// Outlier rejection (3.1.2 footnote 1, 3.1.3). Thresholds are in pixels and converted to the
/// normalized plane with the camera's mean focal length.
struct OutlierOptions {
  /// "essential" (5-point RANSAC on undistorted normalized points; intrinsics are always known
  /// here), "fundamental" (7/8-point RANSAC on undistorted pixels) or "none".
  std::string epipolar_model = "essential";
  double epipolar_threshold_px = 1.0;  ///< [px] Sampson / epipolar-line distance
  double confidence = 0.999;           ///< [-] RANSAC success probability
  int max_iterations = 500;            ///< [-] cap on RANSAC iterations
  int min_points = 12;                 ///< [-] skip a RANSAC stage with fewer correspondences
  /// Gyro-aided 2-point RANSAC (3.1.3, eq. 3.1-3.5); runs only when the caller passes the
  /// relative rotation of the frame pair.
  bool two_point_ransac = true;
  double two_point_threshold_px = 1.0;  ///< [px] Sampson distance to the rotation-aided epipolar plane
  int two_point_max_iterations = 200;   ///< [-]
  /// [px] rotation-compensated parallax above which a feature must also triangulate in front of
  /// both cameras (cheirality) to count as a 2-point inlier.
  double cheirality_min_parallax_px = 5.0;
  int seed = 20240601;                  ///< [-] seed of every RANSAC stage (deterministic runs)

  template <class V>
  void visitFields(V& v) {
    v("epipolar_model", epipolar_model, "epipolar RANSAC model",
      Constraint::oneOf({"essential", "fundamental", "none"}));
    v("epipolar_threshold_px", epipolar_threshold_px, "[px] epipolar RANSAC inlier threshold",
      Constraint::positive());
    v("confidence", confidence, "[-] RANSAC confidence", Constraint::range(0.5, 0.999999));
    v("max_iterations", max_iterations, "[-] epipolar RANSAC iteration cap", Constraint::range(1, 100000));
    v("min_points", min_points, "[-] fewest correspondences for a RANSAC stage", Constraint::range(8, 100000));
    v("two_point_ransac", two_point_ransac, "[bool] gyro-aided 2-point RANSAC (3.1.3)");
    v("two_point_threshold_px", two_point_threshold_px, "[px] 2-point RANSAC inlier threshold",
      Constraint::positive());
    v("two_point_max_iterations", two_point_max_iterations, "[-] 2-point RANSAC iteration cap",
      Constraint::range(1, 100000));
    v("cheirality_min_parallax_px", cheirality_min_parallax_px,
      "[px] parallax above which 2-point inliers must have positive depth", Constraint::positive());
    v("seed", seed, "[-] RANSAC seed", Constraint::nonNegative());
  }
};

/// All parameters of one camera's front-end.
struct FrontendOptions {
  ClaheOptions clahe;
  DetectorOptions detector;
  KltOptions klt;
  OutlierOptions outliers;

  template <class V>
  void visitFields(V& v) {
    v.section("clahe", clahe, "contrast-limited adaptive histogram equalization (3.1.4)");
    v.section("detector", detector, "Shi-Tomasi detection (3.1.1)");
    v.section("klt", klt, "pyramidal Lucas-Kanade tracking (3.1.2)");
    v.section("outliers", outliers, "RANSAC outlier rejection (3.1.2, 3.1.3)");
  }

  Status validate() const {
    if (klt.window_px % 2 == 0) return Status::Errorf("parameter 'klt.window_px': must be odd, got {}", klt.window_px);
    if (detector.border_px < detector.block_size / 2 + 1)
      return Status::Errorf("parameter 'detector.border_px': must be >= block_size/2 + 1 = {}",
                            detector.block_size / 2 + 1);
    return Status::Ok();
  }
};

}  // namespace msvio
