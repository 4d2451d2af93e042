#include "msvio/pipeline/estimator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <exception>
#include <mutex>

#include <fmt/format.h>
#include <opencv2/core.hpp>

#include "msvio/core/so3.h"
#include "msvio/frontend/two_point_ransac.h"
#include "msvio/selection/trail_selectors.h"

namespace msvio {
namespace {

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

/// Prior state propagated through preintegrated deltas (3.34)-(3.36): the new keyframe's guess.
NavState predict(const NavState& x, const Preintegrator& pre, double g) {
  NavState out = x;
  const double dt = pre.deltaT();
  const Eigen::Vector3d g_w(0, 0, -g);
  const ImuDelta d = pre.corrected(x.b_a, x.b_w);
  out.t_ns = pre.endTime();
  out.p = x.p + x.v * dt + 0.5 * g_w * dt * dt + x.q * d.alpha;
  out.v = x.v + g_w * dt + x.q * d.beta;
  out.q = (x.q * d.gamma).normalized();
  return out;
}

}  // namespace

const char* toString(EstimatorStatus s) {
  switch (s) {
    case EstimatorStatus::kWaitingForMotion:
      return "waiting-for-motion";
    case EstimatorStatus::kInitializing:
      return "initializing";
    case EstimatorStatus::kTracking:
      return "tracking";
    case EstimatorStatus::kLost:
      return "lost";
  }
  return "unknown";
}

Result<std::unique_ptr<Estimator>> Estimator::create(const EstimatorOptions& options_in, const Rig& rig) {
  if (Status s = rig.validate(); !s.ok()) return s;
  // IMU noise precedence (docs/architecture.md): the rig's calibration, then configured overrides.
  EstimatorOptions options = options_in;
  options.imu = options_in.imu.withNoiseFrom(rig.imu);
  if (Status s = validateOptions(options); !s.ok()) return s;
  if (options.master_camera >= static_cast<int>(rig.cameras.size())) {
    return Status::Errorf("estimator: master camera {} but the rig has {} cameras", options.master_camera,
                          rig.cameras.size());
  }
  // The estimator's body frame is the IMU (exact for an IMU anywhere on the rig, no angular
  // acceleration needed): every camera is re-expressed in it once, here.
  std::vector<CameraCalibration> cameras = rig.cameras;
  if (!rig.imuIsBody()) {
    for (size_t k = 0; k < cameras.size(); ++k) cameras[k].T_bc = rig.T_ic(static_cast<int>(k));
  }
  auto cam = Camera::create(cameras[options.master_camera]);
  if (!cam.ok()) return cam.status();
  auto tracker = FeatureTracker::create(options.frontend, *cam, options.master_camera);
  if (!tracker.ok()) return tracker.status();
  auto selector = KeyframeSelector::create(options.keyframes, cam->calibration().fx);
  if (!selector.ok()) return selector.status();
  return std::unique_ptr<Estimator>(new Estimator(options, rig, std::move(cameras), std::move(*cam),
                                                   std::move(*tracker), std::move(*selector)));
}

Estimator::Estimator(const EstimatorOptions& options, Rig rig, std::vector<CameraCalibration> cameras,
                     Camera master, FeatureTracker tracker, KeyframeSelector selector)
    : options_(options),
      rig_(std::move(rig)),
      cameras_(std::move(cameras)),
      to_body_(rig_.imu.T_bi, options.imu.L_w, rig_.imuIsBody()),
      master_(std::move(master)),
      tracker_(std::move(tracker)),
      selector_(std::move(selector)),
      propagator_(options.imu) {
  for (const CameraCalibration& c : cameras_) calibration_.push_back({c.T_bc, toSec(c.time_offset_ns)});
  if (options_.realtime) worker_ = std::thread([this] { workerLoop(); });
  if (pipelined()) pipe_worker_ = std::thread([this] { pipelineLoop(); });
}

Estimator::~Estimator() {
  if (pipe_worker_.joinable()) {
    {
      std::lock_guard<std::mutex> lk(pipe_mu_);
      pipe_stop_ = true;
      pipe_queue_.clear();
    }
    pipe_cv_.notify_all();
    pipe_worker_.join();
  }
  if (!worker_.joinable()) return;
  {
    std::lock_guard<std::recursive_mutex> lk(mu_);
    stop_ = true;
    jobs_.clear();
  }
  cv_.notify_all();
  worker_.join();
}

void Estimator::emit(Timestamp t_ns, const std::string& what) {
  std::lock_guard<std::recursive_mutex> lk(mu_);
  if (on_event_) on_event_(t_ns, what);
}

void Estimator::setStatus(EstimatorStatus s, Timestamp t_ns, const std::string& why) {
  std::lock_guard<std::recursive_mutex> lk(mu_);
  if (s != status_) emit(t_ns, fmt::format("{} -> {}: {}", toString(status_), toString(s), why));
  status_ = s;
}

Status Estimator::frontendImu(const ImuSample& s) {
  if (!s.acc.allFinite() || !s.gyro.allFinite()) {
    return Status::Errorf("IMU sample at {} ns is not finite: ignored", s.t_ns);
  }
  // Beyond any sensor's range: a corrupt reading, not motion (one such sample integrated would
  // throw the state far off and cost a reset).
  if (s.acc.cwiseAbs().maxCoeff() > options_.imu.max_acc_m_s2) {
    return Status::Errorf("IMU sample at {} ns: accelerometer ({:g}, {:g}, {:g}) m/s^2 exceeds imu.max_acc_m_s2 = "
                          "{:g} on an axis: ignored",
                          s.t_ns, s.acc.x(), s.acc.y(), s.acc.z(), options_.imu.max_acc_m_s2);
  }
  if (s.gyro.cwiseAbs().maxCoeff() > options_.imu.max_gyro_rad_s) {
    return Status::Errorf("IMU sample at {} ns: gyroscope ({:g}, {:g}, {:g}) rad/s exceeds imu.max_gyro_rad_s = "
                          "{:g} on an axis: ignored",
                          s.t_ns, s.gyro.x(), s.gyro.y(), s.gyro.z(), options_.imu.max_gyro_rad_s);
  }
  if (!fe_imu_.empty() && s.t_ns <= fe_imu_.back().t_ns) {
    return Status::Errorf("IMU sample at {} ns is not after the previous one ({} ns): ignored", s.t_ns,
                          fe_imu_.back().t_ns);
  }
  // The back-end stage clears its buffer at the same gaps (no integration may span them).
  if (!fe_imu_.empty() && toSec(s.t_ns - fe_imu_.back().t_ns) > options_.max_imu_gap_s) fe_imu_.clear();
  fe_imu_.push_back(s);
  trimFrontendImu();
  return Status::Ok();
}

void Estimator::trimFrontendImu() {
  // The rotation prediction integrates from the last tracked image: keep the samples from the
  // last one at or before it (and at least a second), erased in chunks (amortized).
  if (fe_imu_.size() < 2048) return;
  Timestamp keep_from = fe_imu_.back().t_ns - kNsPerSec;
  if (last_tracked_t_) keep_from = std::min(keep_from, *last_tracked_t_);
  auto it = std::upper_bound(fe_imu_.begin(), fe_imu_.end(), keep_from,
                             [](Timestamp t, const ImuSample& x) { return t < x.t_ns; });
  if (it - fe_imu_.begin() > 1024) fe_imu_.erase(fe_imu_.begin(), it - 1);
}

Status Estimator::addImu(const ImuSample& s) {
  if (Status st = frontendImu(s); !st.ok()) return st;
  if (pipelined()) {
    {
      std::unique_lock<std::mutex> lk(pipe_mu_);
      // Bounded only so that an image-less stretch cannot queue without limit; never dropped.
      pipe_cv_.wait(lk, [this] { return pipe_queue_.size() < kPipeQueueCapacity; });
      pipe_queue_.emplace_back(s);
    }
    pipe_cv_.notify_all();
    return Status::Ok();
  }
  std::lock_guard<std::recursive_mutex> lk(mu_);
  guardedBackendImu(s);
  return Status::Ok();
}

void Estimator::backendImu(const ImuSample& s) {
  if (!imu_.empty()) {
    const double gap_s = toSec(s.t_ns - imu_.back().t_ns);
    if (gap_s > options_.max_imu_gap_s) {
      // Nothing measured the motion across the gap: an IMU factor over it would be a guess, so
      // the window on either side cannot be connected. Start over after the gap.
      const std::string why = fmt::format("IMU gap of {:.3f} s ({:.3f} s to {:.3f} s) > max_imu_gap_s {:.3f} s",
                                          gap_s, toSec(imu_.back().t_ns), toSec(s.t_ns), options_.max_imu_gap_s);
      pending_.reset();
      BackendJob job;
      job.kind = BackendJob::Kind::kImuGap;
      job.t_ns = s.t_ns;
      job.why = why;
      submit(std::move(job));
      imu_.clear();  // no preintegration may span the gap
    } else if (gap_s > options_.imu_gap_notice_s) {
      emit(s.t_ns, fmt::format("IMU gap of {:.3f} s ({:.3f} s to {:.3f} s) bridged by interpolation", gap_s,
                                    toSec(imu_.back().t_ns), toSec(s.t_ns)));
    }
  }
  imu_.push_back(s);
  if (coast_) (void)coast_->addSample(s);
  const bool propagated = propagator_.addSample(s).ok();
  if (pending_ && s.t_ns >= pending_->frame.t_ns) {
    BackendJob job;
    job.frame = std::move(pending_->frame);
    job.timing = pending_->timing;
    job.t0 = pending_->t0;
    pending_.reset();
    submit(std::move(job));
  }
  if (propagated && on_imu_ && status_ == EstimatorStatus::kTracking && propagator_.hasState()) {
    const NavState& x = propagator_.latest();
    Eigen::Vector3d w = Eigen::Vector3d::Zero();  // the lever-arm velocity's ω_i, body ≠ IMU only
    if (!to_body_.identity()) w = correctGyro(options_.imu.L_w, s.gyro, x.b_w);
    OdometryOutput out = toOutput(chained(x), w);
    out.t_ns = s.t_ns;
    on_imu_(out);
  }
}

std::vector<CameraCalibrationEstimate> Estimator::calibration() const {
  std::lock_guard<std::recursive_mutex> lk(mu_);
  std::vector<CameraCalibrationEstimate> out = calibration_;
  for (auto& c : out) c.T_ic = rig_.imu.T_bi * c.T_ic;
  return out;
}

Eigen::Vector3d Estimator::accScale() const {
  std::lock_guard<std::recursive_mutex> lk(mu_);
  return acc_scale_;
}

void Estimator::keepCalibration() {
  if (!options_.window.calibration.any() || !window_) return;
  std::lock_guard<std::recursive_mutex> lk(mu_);  // backendImage reads it (real-time: another thread)
  for (size_t cam = 0; cam < calibration_.size(); ++cam) calibration_[cam] = window_->calibration(static_cast<int>(cam));
  acc_scale_ = window_->accScale();
}

std::optional<double> Estimator::frameTimeOffset(const FeatureFrame& /*frame*/) const {
  // The offset backendImage placed the keyframe with: the current estimate (it changes only in
  // processKeyframe, after the keyframe was added; real-time mode may have placed it one
  // optimization earlier, a difference below the estimate's own uncertainty).
  if (!options_.window.calibration.estimate_time_offset) return std::nullopt;
  std::lock_guard<std::recursive_mutex> lk(mu_);
  return calibration_[static_cast<size_t>(options_.master_camera)].time_offset_s;
}

std::vector<WindowObservation> Estimator::toObservations(const FeatureFrame& f) const {
  std::vector<WindowObservation> out;
  out.reserve(f.features.size());
  for (const auto& o : f.features) out.push_back({f.cam_id, o.id, o.xn, o.velocity});
  return out;
}

std::optional<Eigen::Matrix3d> Estimator::predictRotation(Timestamp t_ns, const Eigen::Vector3d& b_w) const {
  // Gyro-predicted camera rotation since the previous tracked image (eq. 3.1-3.2). The IMU
  // sample after the image may not have arrived yet (it usually has not at 15 Hz / 200 Hz):
  // then the last reading is held over the remaining few milliseconds.
  constexpr Timestamp kMaxHold = 50'000'000;  // [ns] longer: no prediction
  if (!last_tracked_t_ || fe_imu_.empty() || fe_imu_.back().t_ns < *last_tracked_t_) return std::nullopt;
  const Timestamp t_end = std::min(t_ns, fe_imu_.back().t_ns);
  if (t_ns - t_end > kMaxHold) return std::nullopt;
  auto q = integrateGyro(fe_imu_, *last_tracked_t_, t_end, b_w);
  if (!q.ok()) return std::nullopt;
  Eigen::Quaterniond q_total = *q;
  if (t_end < t_ns) {
    q_total = (q_total * expQuat(Eigen::Vector3d((fe_imu_.back().gyro - b_w) * toSec(t_ns - t_end)))).normalized();
  }
  return cameraRelativeRotation(master_.calibration().T_bc.R(), q_total);
}

void Estimator::updateVisualHealth(Timestamp t_ns, int tracked, bool dark, double contrast) {
  const FailureOptions& f = options_.failure;
  if (dark != dark_) {
    emit(t_ns, dark ? fmt::format("image dark/blank (intensity std-dev {:.2f} DN < {:.2f}): not tracked",
                                       contrast, f.min_image_contrast_dn)
                         : fmt::format("image texture back (intensity std-dev {:.2f} DN)", contrast));
  }
  dark_ = dark;
  if (tracked >= f.min_tracked_features) {
    if (starved_since_ && status_ == EstimatorStatus::kTracking) {
      emit(t_ns, fmt::format("visual tracking back after {:.2f} s of IMU-only coasting", toSec(t_ns - *starved_since_)));
    }
    starved_since_.reset();
    return;
  }
  if (!starved_since_) {
    starved_since_ = t_ns;
    if (status_ == EstimatorStatus::kTracking) {
      emit(t_ns, fmt::format("visual tracking lost ({} features tracked < {}): coasting on the IMU", tracked,
                                  f.min_tracked_features));
    }
  }
  const double outage_s = toSec(t_ns - *starved_since_);
  if (tracking_ && outage_s > f.max_visual_outage_s) {
    BackendJob job;
    job.kind = BackendJob::Kind::kVisualOutage;
    job.t_ns = t_ns;
    job.segment = static_cast<int>(segments_.size()) - 1;
    job.why = fmt::format("failure detected: {} features tracked for {:.2f} s > max_visual_outage_s {:.2f} s{}",
                          tracked, outage_s, f.max_visual_outage_s, dark ? " (images dark)" : "");
    submit(std::move(job));
  }
}

Status Estimator::addImage(const ImageFrame& frame_cam) {
  if (frame_cam.cam_id != options_.master_camera) return Status::Ok();  // secondary cameras: later (Ch. 5)
  // The one place a camera stamp enters: from here on (rotation prediction, preintegration
  // intervals, initialization, outputs) every stage sees the IMU clock, t_imu = t_cam + t_d.
  ImageFrame frame = frame_cam;
  frame.t_ns = rig_.imuTime(frame.cam_id, frame_cam.t_ns);
  FrameResult r;
  Status st;
  try {
    st = frontendImage(frame, r);
  } catch (const std::exception& e) {
    // OpenCV and Eigen report some failures by throwing: the frame is rejected like bad input.
    return Status::Errorf("image at {} ns: front-end error: {}: ignored", frame.t_ns, e.what());
  }
  if (!r.accepted) return st;  // rejected before the back-end needs to know about it
  if (pipelined()) {
    {
      std::lock_guard<std::mutex> lk(pipe_mu_);
      ++frames_handed_;
      pipe_queue_.emplace_back(std::move(r));
    }
    pipe_cv_.notify_all();
    return st;
  }
  {
    // Real-time mode: the back-end thread waits for this lock only between its steps.
    std::lock_guard<std::recursive_mutex> lk(mu_);
    ++frames_handed_;
    guardedBackendImage(r);
  }
  return st;
}

Status Estimator::frontendImage(const ImageFrame& frame, FrameResult& r) {
  if (last_image_t_ && frame.t_ns <= *last_image_t_) {
    return Status::Errorf("image at {} ns is not after the previous one ({} ns): ignored", frame.t_ns, *last_image_t_);
  }
  if (fe_imu_.empty() || fe_imu_.front().t_ns > frame.t_ns) {
    return Status::Errorf("image at {} ns precedes the IMU stream: ignored", frame.t_ns);
  }
  const CameraCalibration& calib = master_.calibration();
  if (frame.image.empty() || frame.image.cols != calib.width || frame.image.rows != calib.height) {
    return Status::Errorf("image at {} ns is {}x{} but camera {} is {}x{}: ignored", frame.t_ns, frame.image.cols,
                          frame.image.rows, frame.cam_id, calib.width, calib.height);
  }
  // Pipelined: may wait for the back-end (before t0, so timing.csv shows the front-end's work).
  const Eigen::Vector3d b_w = predictionGyroBias();
  const auto t0 = std::chrono::steady_clock::now();
  // Dark or blank frame (lights off, lens covered): its "features" would be sensor noise.
  double contrast = -1.0;
  if (frame.image.type() == CV_8UC1) {
    cv::Scalar mean, stddev;
    cv::meanStdDev(frame.image, mean, stddev);
    contrast = stddev[0];
  }
  if (contrast >= 0.0 && contrast < options_.failure.min_image_contrast_dn) {
    last_image_t_ = frame.t_ns;
    r.accepted = true;
    r.t_ns = frame.t_ns;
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
  auto decision = selector_.decide(*features);
  if (!decision.ok()) return decision.status();  // still a tracked frame for the visual health
  if (!decision->is_keyframe) return Status::Ok();
  r.is_keyframe = true;
  r.timing.t_ns = frame.t_ns;
  r.timing.tracked = r.tracked;
  r.timing.frontend_ms = msSince(t0);
  r.t0 = t0;
  r.frame = std::move(*features);
  return Status::Ok();
}

void Estimator::backendImage(FrameResult& r) {
  beginBackendImage();
  be_last_image_t_ = r.t_ns;
  updateVisualHealth(r.t_ns, r.tracked, r.dark, r.contrast);
  if (!r.is_keyframe) return;
  if (options_.window.calibration.estimate_time_offset) {
    // The keyframe's state is placed at the current estimate of the camera time offset (App. E.2.6
    // step 5): addImage applied the rig's offset; the change estimated since moves the keyframe.
    const int cam = options_.master_camera;
    const double change_s =
        calibration_[static_cast<size_t>(cam)].time_offset_s - toSec(rig_.cameras[static_cast<size_t>(cam)].time_offset_ns);
    r.frame.t_ns += static_cast<Timestamp>(std::llround(change_s * 1e9));
    r.t_ns = r.frame.t_ns;
  }
  if (imu_.back().t_ns < r.t_ns) {
    // The IMU sample that closes the interval has not arrived: the keyframe waits for it.
    if (pending_) {
      emit(pending_->frame.t_ns, fmt::format("keyframe at {} ns dropped: the IMU stream stalled at {} ns",
                                             pending_->frame.t_ns, imu_.back().t_ns));
    }
    pending_ = PendingKeyframe{std::move(r.frame), r.timing, r.t0};
    return;
  }
  BackendJob job;
  job.frame = std::move(r.frame);
  job.timing = r.timing;
  job.t0 = r.t0;
  submit(std::move(job));
}

void Estimator::finishKeyframe(const FeatureFrame& frame, KeyframeTiming& timing,
                               std::chrono::steady_clock::time_point t0) {
  processKeyframe(frame, timing);
  std::lock_guard<std::recursive_mutex> lk(mu_);
  timing.total_ms = msSince(t0);  // real-time mode: includes the wait for the back-end
  if (on_timing_) {
    on_timing_(timing);
  } else {
    timings_.push_back(timing);
  }
  trimImuBuffer();
}

void Estimator::processKeyframe(const FeatureFrame& frame, KeyframeTiming& timing) {
  if (!window_) {
    if (status_ == EstimatorStatus::kLost) setStatus(EstimatorStatus::kInitializing, frame.t_ns, "re-initializing");
    init_frames_.push_back(frame);
    while (static_cast<int>(init_frames_.size()) > options_.init_keyframes) init_frames_.pop_front();
    if (static_cast<int>(init_frames_.size()) == options_.init_keyframes) tryInitialize(timing);
    return;
  }
  const NavState last = window_->latest();
  std::unique_lock<std::recursive_mutex> lk(mu_);
  auto pre = Preintegrator::fromBuffer(options_.imu, imu_, last.t_ns, frame.t_ns, last.b_a, last.b_w);
  lk.unlock();
  if (!pre.ok()) {
    reset(frame.t_ns, "cannot preintegrate to the new keyframe: " + pre.status().message());
    return;
  }
  const NavState guess = predict(last, *pre, options_.imu.gravity_magnitude);
  if (Status s = window_->addKeyframe(guess, toObservations(frame), std::move(*pre), frameTimeOffset(frame));
      !s.ok()) {
    reset(frame.t_ns, s.message());
    return;
  }
  const auto t_opt = std::chrono::steady_clock::now();
  auto summary = window_->optimize();
  timing.optimize_ms = msSince(t_opt);
  if (!summary.ok()) {
    reset(frame.t_ns, summary.status().message());
    return;
  }
  timing.features = summary->num_features;
  timing.features_per_camera = summary->features_per_camera;
  timing.reprojection_rms_px = summary->reprojection_rms_px;
  keepCalibration();
  const NavState est = window_->latest();
  std::string why;
  if (checkFailure(guess, est, *summary, why)) {
    reset(frame.t_ns, "failure detected: " + why);
    return;
  }
  publish(est);
  lk.lock();
  (void)propagator_.setState(est);
  lk.unlock();
  const auto t_marg = std::chrono::steady_clock::now();
  if (auto m = window_->marginalize(); !m.ok()) reset(frame.t_ns, "marginalization failed: " + m.status().message());
  timing.marginalize_ms = msSince(t_marg);
}

void Estimator::tryInitialize(KeyframeTiming& timing) {
  ++init_attempts_;
  std::vector<InitKeyframe> kfs;
  std::vector<Preintegrator> pre;
  std::unique_lock<std::recursive_mutex> lk(mu_);  // the IMU buffer
  for (size_t k = 0; k < init_frames_.size(); ++k) {
    InitKeyframe kf;
    kf.t_ns = init_frames_[k].t_ns;
    for (const auto& o : init_frames_[k].features) kf.observations.features[o.id] = o.xn;
    kfs.push_back(std::move(kf));
    if (k > 0) {
      auto p = Preintegrator::fromBuffer(options_.imu, imu_, init_frames_[k - 1].t_ns, init_frames_[k].t_ns,
                                         Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
      if (!p.ok()) {
        setStatus(EstimatorStatus::kInitializing, kfs.back().t_ns, p.status().message());
        init_frames_.pop_front();
        return;
      }
      pre.push_back(std::move(*p));
    }
  }
  lk.unlock();
  const Pose T_bc = calibration_[static_cast<size_t>(options_.master_camera)].T_ic;  // the current estimate
  InitResult r = initialize(kfs, pre, T_bc, master_.calibration().fx, options_.init);
  const Timestamp t = kfs.back().t_ns;
  if (!r.success) {
    setStatus(r.failure == InitFailure::kNotEnoughExcitation ? EstimatorStatus::kWaitingForMotion
                                                             : EstimatorStatus::kInitializing,
              t, r.message);
    init_frames_.pop_front();  // retry with the next window
    return;
  }
  std::vector<std::vector<WindowObservation>> obs;
  for (const auto& f : init_frames_) obs.push_back(toObservations(f));
  window_ = std::make_unique<SlidingWindow>(options_.window, options_.imu, cameras_);
  window_->setTrailSelector(selection::makeTrailSelector(options_.window, cameras_));  // window.selection
  // The calibration estimated so far carries over a re-initialization (it is not motion state).
  for (size_t cam = 0; cam < calibration_.size(); ++cam) (void)window_->setCalibration(static_cast<int>(cam), calibration_[cam]);
  (void)window_->setAccScale(acc_scale_);
  if (Status s = window_->initialize(r.states, obs, std::move(pre), r.landmarks_w); !s.ok()) {
    reset(t, "window initialization failed: " + s.message());
    return;
  }
  const auto t_opt = std::chrono::steady_clock::now();
  auto summary = window_->optimize();
  timing.optimize_ms = msSince(t_opt);
  // The part of the accelerometer bias that acts like a tilt: horizontal in the world frame.
  const NavState x0 = window_->latest();
  const double b_a0 = (x0.q * x0.b_a).head<2>().norm();
  const double max_init_rms =
      std::max(options_.failure.max_init_rms_floor_px, options_.failure.max_init_rms_ratio * r.sfm_rms_px);
  const bool rms_conflict = summary.ok() && summary->reprojection_rms_px > max_init_rms;
  if (!summary.ok() || summary->num_features < options_.failure.min_tracked_features ||
      summary->reprojection_rms_px > options_.failure.max_reprojection_rms_px ||
      b_a0 > options_.failure.max_init_acc_bias || rms_conflict) {
    // The alignment can produce a metric solution that the full window then rejects (e.g. an
    // implausible scale puts every depth out of range, or a tilted gravity is absorbed into the
    // accelerometer bias): treat it as a failed attempt and retry with the next window.
    const std::string why =
        !summary.ok() ? summary.status().message()
        : b_a0 > options_.failure.max_init_acc_bias
            ? fmt::format("initial window solve needs a horizontal accelerometer bias of {:.3f} m/s^2 > "
                          "max_init_acc_bias {:.3f} (as large as a {:.1f} deg gravity-direction error: not "
                          "separated from the bias yet)",
                          b_a0, options_.failure.max_init_acc_bias,
                          std::atan2(b_a0, options_.imu.gravity_magnitude) * 180.0 / M_PI)
        : rms_conflict
            ? fmt::format("initial window solve reprojects at {:.2f} px RMS, more than {:.2f} px ({:.1f} x the SfM "
                          "RMS {:.2f} px): the metric alignment conflicts with the images",
                          summary->reprojection_rms_px, max_init_rms, options_.failure.max_init_rms_ratio,
                          r.sfm_rms_px)
            : fmt::format("initial window solve kept {} features at {:.2f} px RMS", summary->num_features,
                          summary->reprojection_rms_px);
    window_.reset();
    setStatus(EstimatorStatus::kInitializing, t, "initialization rejected: " + why);
    emit(t, "initialization rejected: " + why);
    init_frames_.pop_front();
    return;
  }
  init_frames_.clear();
  keepCalibration();
  const NavState est = window_->latest();
  setStatus(EstimatorStatus::kTracking, t,
            fmt::format("{}; window solve: {} features, {:.2f} px RMS, |b_a| {:.3f} m/s^2 ({:.3f} horizontal), "
                        "|b_w| {:.4f} rad/s",
                        r.message, summary->num_features, summary->reprojection_rms_px, est.b_a.norm(), b_a0,
                        est.b_w.norm()));
  bad_reprojection_solves_ = 0;
  lk.lock();
  tracking_ = true;
  TrackingSegment seg;
  seg.index = static_cast<int>(segments_.size());
  seg.t_begin_ns = est.t_ns;
  segments_.push_back(seg);
  starved_since_.reset();
  propagator_ = ImuPropagator(options_.imu);
  for (const auto& s : imu_) {
    if (s.t_ns >= est.t_ns) (void)propagator_.addSample(s);
  }
  (void)propagator_.setState(est);
  chainNewSegment(est);
  lk.unlock();
  publish(est);  // computes the covariance before it takes the lock
  (void)window_->marginalize();
}

bool Estimator::checkFailure(const NavState& guess, const NavState& est, const WindowSolveSummary& s,
                             std::string& why) {
  const FailureOptions& f = options_.failure;
  const double dp = (est.p - guess.p).norm();
  const double dtheta_deg = logQuat(Eigen::Quaterniond(guess.q.conjugate() * est.q)).norm() * 180.0 / M_PI;
  if (!est.p.allFinite() || !est.v.allFinite() || !est.q.coeffs().allFinite()) {
    why = "non-finite state";
  } else if (dp > f.max_position_jump_m) {
    why = fmt::format("position jump {:.2f} m > {:.2f} m", dp, f.max_position_jump_m);
  } else if (dtheta_deg > f.max_rotation_jump_deg) {
    why = fmt::format("rotation jump {:.1f} deg > {:.1f} deg", dtheta_deg, f.max_rotation_jump_deg);
  } else if (est.b_a.norm() > f.max_acc_bias) {
    why = fmt::format("accelerometer bias {:.2f} m/s^2 > {:.2f}", est.b_a.norm(), f.max_acc_bias);
  } else if (est.b_w.norm() > f.max_gyro_bias) {
    why = fmt::format("gyroscope bias {:.3f} rad/s > {:.3f}", est.b_w.norm(), f.max_gyro_bias);
  } else if (s.num_features < f.min_tracked_features) {
    why = fmt::format("{} features in the window < {}", s.num_features, f.min_tracked_features);
  } else {
    bad_reprojection_solves_ = s.reprojection_rms_px > f.max_reprojection_rms_px ? bad_reprojection_solves_ + 1 : 0;
    if (bad_reprojection_solves_ >= f.max_bad_reprojection_solves) {
      why = fmt::format("reprojection RMS above {:.1f} px for {} solves", f.max_reprojection_rms_px,
                        bad_reprojection_solves_);
    }
  }
  return !why.empty();
}

void Estimator::reset(Timestamp t_ns, const std::string& why, bool imu_continuous) {
  std::lock_guard<std::recursive_mutex> lk(mu_);
  ++resets_;
  window_.reset();
  tracking_ = false;
  latest_b_w_.setZero();
  init_frames_.clear();
  bad_reprojection_solves_ = 0;
  if (imu_continuous && propagator_.hasState()) {
    // Keep dead-reckoning from the last keyframe, to anchor the next segment (4.4.2). A
    // failure while dead-reckoning (no new segment yet) keeps the older, still valid anchor.
    coast_ = std::move(propagator_);
    coast_chain_ = T_chain_;
  } else if (!imu_continuous) {
    coast_.reset();
  }
  propagator_ = ImuPropagator(options_.imu);
  pending_.reset();
  if (!segments_.empty() && segments_.back().end_reason.empty()) {
    segments_.back().end_reason = why;
    segments_.back().t_reset_ns = t_ns;
  }
  emit(t_ns, "reset: " + why);
  setStatus(EstimatorStatus::kLost, t_ns, "no odometry until re-initialized");
}

void Estimator::trimImuBuffer() {
  // Keep what the window (or the initialization window) can still need, plus one second.
  Timestamp needed = be_last_image_t_.value_or(0);
  if (window_ && !window_->empty()) needed = std::min(needed, window_->state(0).t_ns);
  if (!init_frames_.empty()) needed = std::min(needed, init_frames_.front().t_ns);
  needed -= kNsPerSec;
  // Erase in chunks so the cost is amortized over many samples.
  if (imu_.size() < 4096 || imu_.front().t_ns >= needed) return;
  auto it = std::lower_bound(imu_.begin(), imu_.end(), needed,
                             [](const ImuSample& s, Timestamp t) { return s.t_ns < t; });
  if (it - imu_.begin() > 1024) imu_.erase(imu_.begin(), it - 1);
}

}  // namespace msvio
