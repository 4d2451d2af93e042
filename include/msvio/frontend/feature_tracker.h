#pragma once
/// @file The per-camera visual front-end (thesis 3.1): CLAHE → pyramid → pyramidal LK →
/// epipolar RANSAC → gyro-aided 2-point RANSAC → minimum separation → Shi-Tomasi top-up →
/// undistortion, velocity (E.16) and quality. docs/frontend.md describes each stage.
///
/// Deterministic: the same image sequence (and rotations) gives the same ids and positions bit
/// for bit; every RANSAC stage is seeded from FrontendOptions::outliers.seed on every call.
/// Timings in FrontendStats are measured for reports only and never feed a decision.

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "msvio/core/status.h"
#include "msvio/core/time.h"
#include "msvio/frontend/clahe.h"
#include "msvio/frontend/feature_frame.h"
#include "msvio/frontend/frontend_options.h"
#include "msvio/sensors/camera.h"

namespace msvio {

/// What happened to the tracks in one call of FeatureTracker::process.
struct FrontendStats {
  int tracks_in = 0;           ///< tracks carried in from the previous frame
  int lost_klt = 0;            ///< LK did not converge
  int lost_border = 0;         ///< tracked outside the border margin, into the mask, or not undistortable
  int rejected_fb = 0;         ///< failed the forward-backward check
  int rejected_epipolar = 0;   ///< essential / fundamental RANSAC outliers
  int rejected_two_point = 0;  ///< gyro-aided 2-point RANSAC outliers
  int removed_separation = 0;  ///< too close to a longer-lived track (3.1.4)
  int detected = 0;            ///< new Shi-Tomasi corners
  int features_out = 0;        ///< features in the output frame
  /// Wall-clock split of the call [ms] (steady_clock; reporting only).
  double ms_clahe = 0, ms_pyramid = 0, ms_klt = 0, ms_ransac = 0, ms_detect = 0, ms_total = 0;
};

class FeatureTracker {
 public:
  /// `mask` (optional): CV_8UC1 of the camera's size, non-zero where features may live; zero
  /// over rig parts in view (3.1.4). Fails on invalid options or a mask of the wrong size/type.
  static Result<FeatureTracker> create(const FrontendOptions& options, const Camera& camera, int cam_id,
                                       const cv::Mat& mask = cv::Mat());

  /// Tracks the features of the previous image into `image` (CV_8UC1 or CV_8UC3 of the camera's
  /// size) and tops them up. `R_ck_ck1` = R_{c_k c_{k+1}}: rotation from this camera frame to the
  /// previous one (eq. 3.1, e.g. from integrateGyro + cameraRelativeRotation); enables the
  /// gyro-aided 2-point RANSAC and the LK prediction. Fails, leaving the tracker unchanged, on an
  /// empty/mis-sized image or a time stamp not after the previous one.
  Result<FeatureFrame> process(Timestamp t_ns, const cv::Mat& image,
                               const std::optional<Eigen::Matrix3d>& R_ck_ck1 = std::nullopt);

  /// Forgets all tracks (ids keep increasing); the next image starts from detection.
  void reset();

  const FrontendStats& lastStats() const { return stats_; }
  const FrontendOptions& options() const { return opts_; }
  const Camera& camera() const { return camera_; }
  int camId() const { return cam_id_; }
  /// The contrast-equalized image of the last call (what detection and LK saw).
  const cv::Mat& equalizedImage() const { return eq_; }

 private:
  struct Track {
    int64_t id = -1;
    int age = 0;
    cv::Point2f px;
    Eigen::Vector2d xn = Eigen::Vector2d::Zero();       ///< undistorted normalized point, this frame
    Eigen::Vector2d xn_prev = Eigen::Vector2d::Zero();  ///< the same in the previous frame (age > 1)
  };

  FeatureTracker(const FrontendOptions& options, const Camera& camera, int cam_id, const cv::Mat& mask);

  void trackExisting(const std::optional<Eigen::Matrix3d>& R_ck_ck1);
  void rejectEpipolar();
  void rejectTwoPoint(const Eigen::Matrix3d& R_ck_ck1);
  void enforceSeparation();
  void detect();
  bool usable(const cv::Point2f& p) const;

  FrontendOptions opts_;
  Camera camera_;
  int cam_id_ = 0;
  double focal_px_ = 1.0;
  Clahe clahe_;
  cv::Mat base_mask_;  ///< user mask AND border margin (255 = allowed)
  cv::Mat det_mask_;   ///< base_mask_ minus discs around the kept tracks (frames that detect)
  cv::Mat gray_, eq_;
  std::vector<cv::Mat> prev_pyr_, cur_pyr_;
  bool have_prev_ = false;
  Timestamp prev_t_ns_ = 0;
  int64_t next_id_ = 0;

  std::vector<Track> tracks_;      ///< sorted by id = by age, oldest first
  std::vector<Track> new_tracks_;  ///< scratch of trackExisting
  std::vector<Eigen::Vector2d> xn_a_, xn_b_;  ///< scratch: RANSAC inputs (previous, current)
  // LK scratch buffers (kept to avoid per-frame allocation).
  std::vector<cv::Point2f> pts_prev_, pts_cur_, pts_back_;
  std::vector<uint8_t> st_, st_back_;
  std::vector<float> err_;
  std::vector<size_t> retry_idx_;
  std::vector<cv::Point2f> retry_prev_, retry_cur_;
  std::vector<uint8_t> retry_st_;
  // Detection scratch buffers.
  cv::Mat eig_;
  std::vector<int32_t> eig_scratch_;
  struct Candidate {
    float score;
    int index;  ///< y * width + x
  };
  std::vector<Candidate> candidates_;
  std::vector<float> nms_rows_;     ///< ring of three 3-pixel row maxima of eig_
  std::vector<uint8_t> nms_flags_;  ///< candidate flags of one row
  std::vector<std::vector<cv::Point2f>> grid_;  ///< min-distance grid of the accepted corners
  FrontendStats stats_;
};

/// Shi-Tomasi response of a whole CV_8UC1 image into `out` (CV_32F, reallocated only when the
/// size changes): the algorithm and scaling of cv::cornerMinEigenVal(image, out, block_size, 3)
/// (equal up to float rounding; block_size <= 31), but streamed through a few cached rows in
/// `scratch` instead of
/// five full-size temporaries (the library call allocates ~13 MB per call, which dominates its
/// cost on machines with expensive page faults).
void shiTomasiResponse(const cv::Mat& image, int block_size, cv::Mat& out, std::vector<int32_t>& scratch);

/// Shi-Tomasi score at the integer pixel nearest `p`, identical to cv::cornerMinEigenVal with
/// the given block size and a 3x3 Sobel (BORDER_REFLECT_101) on a CV_8UC1 image.
double shiTomasiScore(const cv::Mat& image, const cv::Point2f& p, int block_size);

}  // namespace msvio
