#pragma once
/// @file Synchronized stereo left→right matching (thesis 5.1.1, issue 13): the master ("left")
/// camera's features of one instant found in an overlapping secondary ("right") camera's frame of
/// the same instant, so that a new landmark has a second ray across the stereo baseline at once
/// and its depth — the metric scale — is observable without motion.
///
/// Per left feature: the initial guess is the left ray at the feature's depth (FeatureObservation::
/// depth_m) or at StereoMatcherOptions::nominal_depth_m, moved into the right camera with T_rl and
/// projected with the right camera's model; pyramidal LK (cv::calcOpticalFlowPyrLK) from the left to
/// the right contrast-equalized image from that guess; LK back from the right to the left, which
/// must return within max_fb_error_px; the epipolar check on the undistorted normalized plane,
/// d = |f_rᵀ E f_l| / |(E f_l)_{1:2}| · fx_r ≤ epipolar_threshold_px with E = [t_rl]× R_rl; and the
/// two rays must meet in front of both cameras, beyond min_depth_m. Any camera model of sensors/
/// (Camera::project, Camera::pixelToNormalized). Deterministic; no state between calls.

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "msvio/core/pose.h"
#include "msvio/core/status.h"
#include "msvio/frontend/feature_frame.h"
#include "msvio/frontend/stereo_options.h"
#include "msvio/sensors/camera.h"

namespace msvio {

/// What happened to the left features in one StereoMatcher::match call.
struct StereoMatchStats {
  int candidates = 0;         ///< left features whose initial guess falls into the right image
  int lost_klt = 0;           ///< LK did not converge, or left the right image / its border
  int rejected_fb = 0;        ///< failed the forward-backward check
  int rejected_epipolar = 0;  ///< farther than epipolar_threshold_px from the epipolar line
  int rejected_depth = 0;     ///< rays meet behind a camera or nearer than min_depth_m
  int matched = 0;            ///< matches in the output
  double ms = 0.0;            ///< wall clock of the call [ms] (steady_clock; reporting only)
};

class StereoMatcher {
 public:
  /// left, right: the two cameras' calibrations with T_bc in one body frame (T_rl = T_bc,rᵀ T_bc,l).
  /// Fails on invalid options, an invalid camera, or coincident camera centres (no baseline).
  static Result<StereoMatcher> create(const StereoMatcherOptions& options, const CameraCalibration& left,
                                      const CameraCalibration& right);

  /// The left features `left` (one frame of the left camera) found in the right image. Images:
  /// CV_8UC1 of each camera's size, preferably each camera's contrast-equalized image (the two
  /// cameras' exposures differ). Output: t_ns = left.t_ns, cam_id = right_cam_id, landmark_cam =
  /// left.cam_id; per match the left feature's id, age and quality with the right pixel and its
  /// undistorted normalized point (velocity zero). Sorted by id like the input.
  Result<FeatureFrame> match(const FeatureFrame& left, const cv::Mat& left_image, const cv::Mat& right_image,
                             int right_cam_id);

  /// Distance of the right normalized point xn_r from the epipolar line of the left point xn_l,
  /// in right-camera pixels (fx_r scale).
  double epipolarErrorPx(const Eigen::Vector2d& xn_l, const Eigen::Vector2d& xn_r) const;
  /// Depths [m] of the two rays' closest approach along the left and the right ray (least squares);
  /// both negative or tiny for rays that do not meet in front.
  Eigen::Vector2d rayDepths(const Eigen::Vector2d& xn_l, const Eigen::Vector2d& xn_r) const;

  const StereoMatchStats& lastStats() const { return stats_; }
  const StereoMatcherOptions& options() const { return opts_; }
  const Pose& T_rl() const { return T_rl_; }

 private:
  StereoMatcher(const StereoMatcherOptions& o, Camera left, Camera right, const Pose& T_rl);

  StereoMatcherOptions opts_;
  Camera left_, right_;
  Pose T_rl_;          ///< left camera frame → right camera frame
  Eigen::Matrix3d E_;  ///< essential matrix [t_rl]× R_rl
  StereoMatchStats stats_;
  // Scratch, kept between calls to avoid per-frame allocation.
  std::vector<cv::Mat> pyr_l_, pyr_r_;
  std::vector<cv::Point2f> pts_l_, pts_r_, pts_back_;
  std::vector<uint8_t> st_, st_back_;
  std::vector<float> err_;
  std::vector<size_t> index_;
};

}  // namespace msvio
