#pragma once
/// @file One camera's front-end stage (thesis 3.1): input checks, the stage's own copy of the IMU
/// stream for the gyro rotation prediction (eq. 3.1-3.2) with that camera's extrinsic and time
/// offset, the dark-frame check, tracking (CLAHE, KLT, RANSAC) and the keyframe decision. It
/// reads nothing of the back-end: the one back-end → front-end feedback, the gyro bias of the
/// prediction, comes in as an argument (docs/pipeline.md, "Two stages"). One instance per camera
/// is the multi-camera shape (Ch. 5): the master camera's stage decides the keyframes, a secondary
/// camera's stage tracks every frame and hands its features on for the pseudo-keyframes
/// (frontend/pseudo_keyframes.h); each has its own tracker (CLAHE, KLT, RANSAC) and prediction.

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <vector>

#include "msvio/core/measurements.h"
#include "msvio/core/status.h"
#include "msvio/frontend/feature_tracker.h"
#include "msvio/frontend/keyframe_selector.h"
#include "msvio/pipeline/estimator_options.h"
#include "msvio/pipeline/stage_packets.h"
#include "msvio/sensors/calibration.h"
#include "msvio/sensors/camera.h"
#include "msvio/sensors/image_frame.h"

namespace msvio {

/// The checks every IMU sample passes before any stage sees it: finite, and within the sensor's
/// range (imu.max_acc_m_s2, imu.max_gyro_rad_s). The message names the sample and the bound.
Status checkImuSample(const ImuOptions& imu, const ImuSample& s);

class FrontendStage {
 public:
  /// camera: camera cam_id's calibration in the IMU frame (T_bc holding T_ic, the estimator's
  /// body frame being the IMU); time_offset_ns: its clock offset, t_imu = t_cam + offset;
  /// master: the stage decides keyframes (else a secondary camera's, Ch. 5).
  /// mask: the camera's feature mask (Rig::masks; empty: none).
  static Result<std::unique_ptr<FrontendStage>> create(const EstimatorOptions& options,
                                                       const CameraCalibration& camera,
                                                       Timestamp time_offset_ns, int cam_id, bool master = true,
                                                       const cv::Mat& mask = cv::Mat());

  int camId() const { return cam_id_; }
  /// The stage decides keyframes (it holds the keyframe clock: the master camera's, or the camera
  /// it was handed over to, MultiCameraOptions::handover).
  bool isMaster() const { return master_; }
  /// Gives the stage the keyframe clock or takes it away; given, the keyframe decision starts
  /// afresh (its next frame is a keyframe).
  void setKeyframeClock(bool clock);
  const CameraCalibration& calibration() const { return camera_.calibration(); }
  /// The contrast-equalized image of the last tracked frame (the tracker's buffer: reused by the
  /// next frame).
  const cv::Mat& equalizedImage() const { return tracker_.equalizedImage(); }
  /// A stamp of this camera on the IMU clock (the one place a camera stamp is converted).
  Timestamp imuTime(Timestamp t_cam_ns) const { return t_cam_ns + time_offset_ns_; }

  /// An IMU sample (checked with checkImuSample first): the ordering check, then the stage's
  /// buffer for the rotation prediction (cleared at gaps > max_imu_gap_s, as the back-end's).
  Status addImu(const ImuSample& s);
  /// The checks of an image on the IMU clock before any work: order, IMU coverage, size.
  Status checkImage(const ImageFrame& frame) const;
  /// Tracks a checked image, predicting its rotation with gyro bias b_w; fills `out` (accepted
  /// once the image counts for the visual health, even if the keyframe decision then fails).
  Status track(const ImageFrame& frame, const Eigen::Vector3d& b_w, FrontendResult& out);
  /// Hand every tracked image's features over, not only keyframes' (the auxiliary estimator's
  /// downward flow, 4.3.1).
  void setEveryFrame(bool on) { every_frame_ = on; }

 private:
  FrontendStage(const EstimatorOptions& options, Camera camera, Timestamp time_offset_ns, int cam_id, bool master,
                FeatureTracker tracker, KeyframeSelector selector);
  std::optional<Eigen::Matrix3d> predictRotation(Timestamp t_ns, const Eigen::Vector3d& b_w) const;
  void trimImu();

  const int cam_id_;
  bool master_;
  const Timestamp time_offset_ns_;
  const double max_imu_gap_s_;    // EstimatorOptions::max_imu_gap_s [s]
  const double min_contrast_dn_;  // FailureOptions::min_image_contrast_dn [DN]
  Camera camera_;
  FeatureTracker tracker_;
  KeyframeSelector selector_;
  std::vector<ImuSample> imu_buffer_;        // for the rotation prediction only
  std::optional<Timestamp> last_image_t_;    // last accepted frame
  std::optional<Timestamp> last_tracked_t_;  // last frame the tracker ran on (not dark)
  bool every_frame_ = false;
};

}  // namespace msvio
