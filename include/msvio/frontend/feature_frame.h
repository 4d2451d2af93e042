#pragma once
/// @file The packet the visual front-end hands to keyframe selection, initialization and the
/// back-end: one camera image's tracked features (thesis 3.1). Plain data, no OpenCV, so that
/// it can move to core/ unchanged.

#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "msvio/core/time.h"

namespace msvio {

/// One feature observed in one image.
struct FeatureObservation {
  /// Track id, unique per FeatureTracker and increasing with the detection order; together
  /// with FeatureFrame::cam_id it names a track.
  int64_t id = -1;
  /// Number of consecutive frames this track has been observed in, this one included
  /// (1 = detected in this frame). Longer-lived tracks win the minimum-separation rule (3.1.4).
  int age = 0;
  Eigen::Vector2d px = Eigen::Vector2d::Zero();  ///< distorted pixel position [px]
  /// Undistorted normalized-plane point (x/z, y/z) in the camera frame [-].
  Eigen::Vector2d xn = Eigen::Vector2d::Zero();
  /// Normalized-plane velocity from the two most recent frames, eq. E.16:
  /// (xn(t_m) - xn(t_{m-1})) / (t_m - t_{m-1}) [1/s]; zero for a feature detected in this frame.
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();
  /// Shi-Tomasi score: the smaller eigenvalue of the gradient structure tensor at the pixel,
  /// in cv::cornerMinEigenVal's scaling (intensities in [0, 1]) of the contrast-equalized image.
  double quality = 0.0;
  /// [m] depth from a registered depth image, or a stereo match's depth along the landmark
  /// camera's ray (StereoMatcher); NaN when none (the tracker does not fill it).
  double depth_m = std::numeric_limits<double>::quiet_NaN();
  /// Interpolated pseudo-observations (5.2, multicamera.interpolation_noise): the estimated error
  /// of xn — its distance to the next higher-order interpolant through one more frame — on the
  /// normalized plane [-]; 0: as measured (or no estimate).
  double interpolation_error_xn = 0.0;
};

/// All features tracked in one image of camera `cam_id`.
struct FeatureFrame {
  Timestamp t_ns = 0;  ///< image time stamp [ns], camera clock
  int cam_id = 0;      ///< index of the camera in the rig
  /// Stereo matches (StereoMatcher, 5.1.1): the camera whose track ids these are — each feature is
  /// camera cam_id's observation of camera landmark_cam's feature of the same id. −1: cam_id's own
  /// tracks.
  int landmark_cam = -1;
  /// A pseudo-keyframe of pose interpolation (App. F): the stamp its observations were made at
  /// (IMU clock) when it differs from t_ns, the master keyframe's.
  std::optional<Timestamp> observed_ns;
  /// Sorted by id (equivalently: oldest track first).
  std::vector<FeatureObservation> features;
};

}  // namespace msvio
