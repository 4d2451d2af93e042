// One camera's front-end stage (pipeline/frontend_stage.h): input checks, the IMU copy for the
// rotation prediction (eq. 3.1-3.2), dark-frame check, tracking and keyframe decision (3.1).
#include "msvio/pipeline/frontend_stage.h"

#include <algorithm>
#include <chrono>
#include <opencv2/core.hpp>

#include "msvio/core/so3.h"
#include "msvio/frontend/two_point_ransac.h"

namespace msvio {
namespace {

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

Status checkImuSample(const ImuOptions& imu, const ImuSample& s) {
  if (!s.acc.allFinite() || !s.gyro.allFinite()) {
    return Status::Errorf("IMU sample at {} ns is not finite: ignored", s.t_ns);
  }
  // Beyond any sensor's range: a corrupt reading, not motion (one such sample integrated would
  // throw the state far off and cost a reset).
  if (s.acc.cwiseAbs().maxCoeff() > imu.max_acc_m_s2) {
    return Status::Errorf(
        "IMU sample at {} ns: accelerometer ({:g}, {:g}, {:g}) m/s^2 exceeds imu.max_acc_m_s2 = "
        "{:g} on an axis: ignored",
        s.t_ns, s.acc.x(), s.acc.y(), s.acc.z(), imu.max_acc_m_s2);
  }
  if (s.gyro.cwiseAbs().maxCoeff() > imu.max_gyro_rad_s) {
    return Status::Errorf(
        "IMU sample at {} ns: gyroscope ({:g}, {:g}, {:g}) rad/s exceeds imu.max_gyro_rad_s = "
        "{:g} on an axis: ignored",
        s.t_ns, s.gyro.x(), s.gyro.y(), s.gyro.z(), imu.max_gyro_rad_s);
  }
  return Status::Ok();
}

Result<std::unique_ptr<FrontendStage>> FrontendStage::create(const EstimatorOptions& options,
                                                             const CameraCalibration& camera,
                                                             Timestamp time_offset_ns, int cam_id, bool master,
                                                             const cv::Mat& mask) {
  auto cam = Camera::create(camera);
  if (!cam.ok()) return cam.status();
  auto tracker = FeatureTracker::create(options.frontend, *cam, cam_id, mask);
  if (!tracker.ok()) return tracker.status();
  auto selector = KeyframeSelector::create(options.keyframes, cam->calibration().fx);
  if (!selector.ok()) return selector.status();
  return std::unique_ptr<FrontendStage>(new FrontendStage(options, std::move(*cam), time_offset_ns, cam_id, master,
                                                          std::move(*tracker), std::move(*selector)));
}

FrontendStage::FrontendStage(const EstimatorOptions& options, Camera camera, Timestamp time_offset_ns,
                             int cam_id, bool master, FeatureTracker tracker, KeyframeSelector selector)
    : cam_id_(cam_id),
      master_(master),
      time_offset_ns_(time_offset_ns),
      max_imu_gap_s_(options.max_imu_gap_s),
      min_contrast_dn_(options.failure.min_image_contrast_dn),
      camera_(std::move(camera)),
      tracker_(std::move(tracker)),
      selector_(std::move(selector)) {}

void FrontendStage::setKeyframeClock(bool clock) {
  if (clock && !master_) selector_.reset();
  master_ = clock;
}

Status FrontendStage::addImu(const ImuSample& s) {
  if (!imu_buffer_.empty() && s.t_ns <= imu_buffer_.back().t_ns) {
    return Status::Errorf("IMU sample at {} ns is not after the previous one ({} ns): ignored", s.t_ns,
                          imu_buffer_.back().t_ns);
  }
  // The back-end stage clears its buffer at the same gaps (no integration may span them).
  if (!imu_buffer_.empty() && toSec(s.t_ns - imu_buffer_.back().t_ns) > max_imu_gap_s_) imu_buffer_.clear();
  imu_buffer_.push_back(s);
  trimImu();
  return Status::Ok();
}

void FrontendStage::trimImu() {
  // The rotation prediction integrates from the last tracked image: keep the samples from the
  // last one at or before it (and at least a second), erased in chunks (amortized).
  if (imu_buffer_.size() < 2048) return;
  Timestamp keep_from = imu_buffer_.back().t_ns - kNsPerSec;
  if (last_tracked_t_) keep_from = std::min(keep_from, *last_tracked_t_);
  auto it = std::upper_bound(imu_buffer_.begin(), imu_buffer_.end(), keep_from,
                             [](Timestamp t, const ImuSample& x) { return t < x.t_ns; });
  if (it - imu_buffer_.begin() > 1024) imu_buffer_.erase(imu_buffer_.begin(), it - 1);
}

std::optional<Eigen::Matrix3d> FrontendStage::predictRotation(Timestamp t_ns,
                                                              const Eigen::Vector3d& b_w) const {
  // Gyro-predicted camera rotation since the previous tracked image (eq. 3.1-3.2). The IMU
  // sample after the image may not have arrived yet (it usually has not at 15 Hz / 200 Hz):
  // then the last reading is held over the remaining few milliseconds (integrateGyroHeld).
  if (!last_tracked_t_) return std::nullopt;
  const std::optional<Eigen::Quaterniond> q = integrateGyroHeld(imu_buffer_, *last_tracked_t_, t_ns, b_w);
  if (!q) return std::nullopt;
  return cameraRelativeRotation(camera_.calibration().T_bc.R(), *q);
}

Status FrontendStage::checkImage(const ImageFrame& frame) const {
  if (last_image_t_ && frame.t_ns <= *last_image_t_) {
    return Status::Errorf("image at {} ns is not after the previous one ({} ns): ignored", frame.t_ns,
                          *last_image_t_);
  }
  if (imu_buffer_.empty() || imu_buffer_.front().t_ns > frame.t_ns) {
    return Status::Errorf("image at {} ns precedes the IMU stream: ignored", frame.t_ns);
  }
  const CameraCalibration& calib = camera_.calibration();
  if (frame.image.empty() || frame.image.cols != calib.width || frame.image.rows != calib.height) {
    return Status::Errorf("image at {} ns is {}x{} but camera {} is {}x{}: ignored", frame.t_ns,
                          frame.image.cols, frame.image.rows, frame.cam_id, calib.width, calib.height);
  }
  return Status::Ok();
}

Status FrontendStage::track(const ImageFrame& frame, const Eigen::Vector3d& b_w, FrontendResult& r) {
  const auto t0 = std::chrono::steady_clock::now();
  // Dark or blank frame (lights off, lens covered): its "features" would be sensor noise.
  double contrast = -1.0;
  if (frame.image.type() == CV_8UC1) {
    cv::Scalar mean, stddev;
    cv::meanStdDev(frame.image, mean, stddev);
    contrast = stddev[0];
  }
  r.cam_id = cam_id_;
  r.clock = master_;
  if (contrast >= 0.0 && contrast < min_contrast_dn_) {
    last_image_t_ = frame.t_ns;
    r.accepted = true;
    r.t_ns = frame.t_ns;
    r.frame.t_ns = frame.t_ns;  // a secondary camera's dark frame: no features at this instant
    r.frame.cam_id = cam_id_;
    r.dark = true;
    r.contrast = contrast;
    return Status::Ok();
  }
  auto features = tracker_.process(frame.t_ns, frame.image, predictRotation(frame.t_ns, b_w));
  if (!features.ok()) return features.status();
  last_image_t_ = frame.t_ns;
  last_tracked_t_ = frame.t_ns;
  r.accepted = true;
  r.t_ns = frame.t_ns;
  r.contrast = contrast;
  for (const auto& o : features->features) r.tracked += o.age >= 2 ? 1 : 0;
  if (!master_) {  // every frame goes on to the pseudo-keyframes (Ch. 5); keyframes are the master's
    r.frame = std::move(*features);
    return Status::Ok();
  }
  auto decision = selector_.decide(*features);
  if (!decision.ok()) return decision.status();  // still a tracked frame for the visual health
  if (!decision->is_keyframe) {
    if (every_frame_) r.frame = std::move(*features);  // for the auxiliary estimator's flow (4.3.1)
    return Status::Ok();
  }
  r.is_keyframe = true;
  r.timing.t_ns = frame.t_ns;
  r.timing.tracked = r.tracked;
  r.timing.frontend_ms = msSince(t0);
  r.t0 = t0;
  r.frame = std::move(*features);
  return Status::Ok();
}

}  // namespace msvio
