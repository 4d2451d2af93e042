// The back-end stage (pipeline/backend_stage.h): the bookkeeping of the IMU stream and the
// images in stream order, the jobs it hands on (keyframes, resets), keyframe processing, resets,
// and the online calibration carried over resets. Initialization and the failure checks:
// backend_stage_init.cpp.
#include "msvio/pipeline/backend_stage.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>

#include "msvio/core/so3.h"
#include "msvio/frontend/two_point_ransac.h"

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

bool isKeyframeJob(const BackendJob& j) { return j.kind == BackendJob::Kind::kKeyframe; }

/// The options with what the window derives from other sections: multicamera.interpolation: imu
/// has it take a secondary frame's observations at the keyframe state propagated with the IMU to
/// the frame's own time.
EstimatorOptions withDerivedWindowOptions(EstimatorOptions o) {
  o.window.observation_pose_from_imu =
      o.multicamera.mode == MultiCameraMode::kAsynchronous && o.multicamera.interpolation == TrailInterpolation::kImu;
  return o;
}

}  // namespace

BackendStage::BackendStage(const EstimatorOptions& options, const Rig& rig,
                           std::vector<CameraCalibration> cameras, double master_fx, OdometryManager& odom)
    : options_(withDerivedWindowOptions(options)), rig_(rig), cameras_(std::move(cameras)), master_fx_(master_fx), odom_(odom) {
  for (const CameraCalibration& c : cameras_) calibration_.push_back({c.T_bc, toSec(c.time_offset_ns)});
  imu_intrinsics_.L_a = options_.imu.L_a;
  imu_intrinsics_.L_w = options_.imu.L_w;
  tracked_by_camera_.assign(cameras_.size(), 0);
  clock_cam_ = options_.master_camera;
  if (options_.multicamera.mode != MultiCameraMode::kOff) {
    // With hand-over every camera may be secondary (the master too, while another clocks).
    std::vector<int> secondary;
    for (int c = 0; c < static_cast<int>(cameras_.size()); ++c) {
      if (c != options_.master_camera || options_.multicamera.handover) secondary.push_back(c);
    }
    assembler_.emplace(options_.multicamera, std::move(secondary));
    if (options_.multicamera.derotate) {
      assembler_->setCameraRotation(
          [this](int cam, Timestamp from, Timestamp to) { return cameraRotation(cam, from, to); });
    }
  }
  odom_.setEventSink([this](Timestamp t_ns, const std::string& what) { emit(t_ns, what); });
}

std::optional<Eigen::Quaterniond> BackendStage::cameraRotation(int cam, Timestamp from, Timestamp to) const {
  if (from == to) return Eigen::Quaterniond::Identity();
  std::lock_guard<std::recursive_mutex> lk(mu_);
  // γ = R_{b(t0) b(t1)} over [t0, t1] from the gyro at the latest bias estimate (midpoint rule),
  // the newest reading held past the last sample as in the front-end's prediction
  // (integrateGyroHeld); the
  // camera's rotation is that of the body seen through its extrinsic (cameras_ hold T_ic).
  const Timestamp t0 = std::min(from, to), t1 = std::max(from, to);
  GyroIntegration how;
  how.L_w = options_.imu.L_w;
  how.midpoint = true;  // second order: the bracket spans up to 67 ms of fast rotation
  const std::optional<Eigen::Quaterniond> q = integrateGyroHeld(imu_, t0, t1, latest_b_w_, how);
  if (!q) return std::nullopt;
  const Eigen::Quaterniond& gamma = *q;
  const Eigen::Quaterniond R_to_from = from < to ? gamma.inverse() : gamma;
  const Eigen::Quaterniond& q_ic = cameras_[static_cast<size_t>(cam)].T_bc.q;
  return q_ic.inverse() * R_to_from * q_ic;
}

void BackendStage::emit(Timestamp t_ns, const std::string& what) {
  std::lock_guard<std::recursive_mutex> lk(mu_);
  if (on_event_) on_event_(t_ns, what);
}

void BackendStage::setStatus(EstimatorStatus s, Timestamp t_ns, const std::string& why) {
  std::lock_guard<std::recursive_mutex> lk(mu_);
  if (s != status_) emit(t_ns, fmt::format("{} -> {}: {}", toString(status_), toString(s), why));
  status_ = s;
}

void BackendStage::addImu(const ImuSample& s) {
  try {
    imuStep(s);
  } catch (const std::exception& e) {
    recoverFromException(s.t_ns, e.what());
  } catch (...) {
    recoverFromException(s.t_ns, "unknown exception");
  }
}

void BackendStage::addFrame(FrontendResult& r) {
  image_begun_ = false;
  try {
    frameStep(r);
  } catch (const std::exception& e) {
    recoverFromException(r.t_ns, e.what());
  } catch (...) {
    recoverFromException(r.t_ns, "unknown exception");
  }
  // The front-end's prediction for a later image waits for this image's view.
  if (!image_begun_ && on_image_begun_) on_image_begun_(latest_b_w_);
}

void BackendStage::addRange(const RangeSample& s) {
  try {
    odom_.addRange(s);
  } catch (const std::exception& e) {
    recoverFromException(s.t_ns, e.what());
  }
}

void BackendStage::recoverFromException(Timestamp t_ns, const std::string& what) {
  // An exception must never leave a thread (std::terminate): whatever threw (a solver, an
  // allocation, a user callback), the window may be half updated, so it is dropped as after a
  // failure and the estimator re-initializes. Nothing may escape from here either.
  try {
    reset(t_ns, "back-end error: " + what, /*imu_continuous=*/false);
  } catch (...) {
    // Only a throwing event callback gets here: reset() changes the state before it reports,
    // all but the status, and there is nobody left to tell.
    std::lock_guard<std::recursive_mutex> lk(mu_);
    status_ = EstimatorStatus::kLost;
  }
}

void BackendStage::imuStep(const ImuSample& s) {
  if (!imu_.empty()) {
    const double gap_s = toSec(s.t_ns - imu_.back().t_ns);
    if (gap_s > options_.max_imu_gap_s) {
      // Nothing measured the motion across the gap: an IMU factor over it would be a guess, so
      // the window on either side cannot be connected. Start over after the gap.
      const std::string why =
          fmt::format("IMU gap of {:.3f} s ({:.3f} s to {:.3f} s) > max_imu_gap_s {:.3f} s", gap_s,
                      toSec(imu_.back().t_ns), toSec(s.t_ns), options_.max_imu_gap_s);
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
  const bool propagated = odom_.propagate(s);
  if (pending_ && s.t_ns >= pending_->frame.t_ns && !awaitsSecondary(pending_->frame.t_ns)) submitPending();
  odom_.publishImuRate(s, propagated, status_);
  if (auto why = odom_.takePrimaryRestart()) {
    BackendJob job;
    job.kind = BackendJob::Kind::kPrimaryRestart;
    job.t_ns = s.t_ns;
    job.why = std::move(*why);
    submit(std::move(job));
  }
}

void BackendStage::submitPending() {
  PendingKeyframe p = std::move(*pending_);
  pending_.reset();
  submitKeyframe(std::move(p.frame), p.timing, p.t0);
}

void BackendStage::submitKeyframe(FeatureFrame frame, const KeyframeTiming& timing,
                                  std::chrono::steady_clock::time_point t0) {
  BackendJob job;
  job.frame = std::move(frame);
  job.timing = timing;
  job.t0 = t0;
  if (assembler_) job.secondary = assembler_->takeReady();  // what arrived before this keyframe (5.3.2)
  for (FeatureFrame& f : stereo_ready_) {
    if (f.t_ns == job.frame.t_ns) job.timing.stereo_matches = static_cast<int>(f.features.size());
    job.secondary.push_back(std::move(f));
  }
  stereo_ready_.clear();
  submit(std::move(job));
}

void BackendStage::secondaryStep(FrontendResult& r) {
  tracked_by_camera_[static_cast<size_t>(r.cam_id)] = r.dark ? 0 : r.tracked;
  // A downward camera beside a forward primary (thesis 4.3.1): its tracks feed the flow whether
  // or not the window uses them (multicamera.mode); a dark frame has none (the flow skips it).
  if (odom_.auxEnabled() && r.cam_id == aux_flow_camera_) odom_.addDownwardFeatures(r.frame, r.t_ns);
  if (!assembler_) return;
  const StereoMatcherOptions& st = options_.multicamera.stereo;
  // Stereo without the stereo camera's own tracks: only its matches enter the window (an empty
  // frame still tells the assembler that the instant's frame came).
  if (st.enabled && !st.keep_secondary_tracks && r.cam_id == st.camera) r.frame.features.clear();
  assembler_->addFrame(r.frame);
  // Synchronized: the master keyframe of this instant may have waited for this frame.
  if (pending_ && !imu_.empty() && imu_.back().t_ns >= pending_->frame.t_ns && !awaitsSecondary(pending_->frame.t_ns))
    submitPending();
}

void BackendStage::frameStep(FrontendResult& r) {
  if (on_image_begun_) on_image_begun_(latest_b_w_);
  image_begun_ = true;
  if (r.stereo) {
    // The matches of a keyframe still waiting (normally: the secondary frame completes the instant).
    if (pending_ && pending_->frame.t_ns == r.stereo->t_ns) pending_->timing.stereo_ms = r.stereo_ms;
    if (r.is_keyframe && r.t_ns == r.stereo->t_ns) r.timing.stereo_ms = r.stereo_ms;
    stereo_ready_.push_back(std::move(*r.stereo));
    r.stereo.reset();
  }
  if (!r.clock) {
    secondaryStep(r);
    return;
  }
  if (r.cam_id != clock_cam_) {
    // Master-camera hand-over (MultiCameraOptions::handover): this camera's keyframes drive the
    // window from now on; the window continues (an initialization restarts on this camera).
    emit(r.t_ns, fmt::format("keyframe clock handed from camera {} to camera {}", clock_cam_, r.cam_id));
    clock_cam_ = r.cam_id;
    if (!window_) {
      init_frames_.clear();
      init_secondary_.clear();
    }
  }
  if (pending_ && assembler_ && !imu_.empty() && imu_.back().t_ns >= pending_->frame.t_ns) {
    // It waited only for synchronized secondary frames that did not come: the next master frame
    // ends the wait (a secondary camera never holds the window longer).
    submitPending();
  }
  last_image_t_ = r.t_ns;
  int tracked = r.tracked;
  if (assembler_) {
    // Several cameras: the window keeps its constraints while the cameras together track enough
    // (the keyframes still need the master camera's frames: a dark master frame counts 0).
    tracked_by_camera_[static_cast<size_t>(r.cam_id)] = r.tracked;
    tracked = 0;
    for (const int n : tracked_by_camera_) tracked += n;
    if (r.dark) tracked = 0;
  }
  updateVisualHealth(r.t_ns, tracked, r.dark, r.contrast);
  // The auxiliary estimator's flow camera (the master here, set to hand over every tracked
  // image), whichever camera holds the keyframe clock.
  if (odom_.auxEnabled() && r.cam_id == aux_flow_camera_) odom_.addDownwardFeatures(r.frame, r.t_ns);
  if (!r.is_keyframe || !odom_.primaryEnabled()) return;  // at rest the primary gets no keyframes (4.4.1)
  if (options_.window.calibration.estimate_time_offset) {
    // The keyframe's state is placed at the current estimate of the camera time offset (App. E.2.6
    // step 5): the front-end applied the rig's offset; the change estimated since moves the keyframe.
    const int cam = options_.master_camera;
    const double change_s = calibration_[static_cast<size_t>(cam)].time_offset_s -
                            toSec(rig_.cameras[static_cast<size_t>(cam)].time_offset_ns);
    r.frame.t_ns += static_cast<Timestamp>(std::llround(change_s * 1e9));
    r.t_ns = r.frame.t_ns;
  }
  if (assembler_) assembler_->addKeyframe(r.t_ns, r.cam_id);
  if (imu_.back().t_ns < r.t_ns || awaitsSecondary(r.t_ns)) {
    // The IMU sample that closes the interval has not arrived (or, synchronized cameras, their
    // frames of this instant): the keyframe waits for it.
    if (pending_) {
      emit(pending_->frame.t_ns, fmt::format("keyframe at {} ns dropped: the IMU stream stalled at {} ns",
                                             pending_->frame.t_ns, imu_.back().t_ns));
    }
    pending_ = PendingKeyframe{std::move(r.frame), r.timing, r.t0};
    return;
  }
  submitKeyframe(std::move(r.frame), r.timing, r.t0);
}

void BackendStage::updateVisualHealth(Timestamp t_ns, int tracked, bool dark, double contrast) {
  const FailureOptions& f = options_.failure;
  if (dark != dark_) {
    emit(t_ns, dark ? fmt::format("image dark/blank (intensity std-dev {:.2f} DN < {:.2f}): not tracked",
                                  contrast, f.min_image_contrast_dn)
                    : fmt::format("image texture back (intensity std-dev {:.2f} DN)", contrast));
  }
  dark_ = dark;
  if (tracked >= f.min_tracked_features) {
    if (starved_since_ && status_ == EstimatorStatus::kTracking) {
      emit(t_ns, fmt::format("visual tracking back after {:.2f} s of IMU-only coasting",
                             toSec(t_ns - *starved_since_)));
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
    job.segment = odom_.currentSegment();
    job.why =
        fmt::format("failure detected: {} features tracked for {:.2f} s > max_visual_outage_s {:.2f} s{}",
                    tracked, outage_s, f.max_visual_outage_s, dark ? " (images dark)" : "");
    submit(std::move(job));
  }
}

void BackendStage::submit(BackendJob job) {
  // Real-time mode (a threaded job link): at most one keyframe waits, the newest replaces it (its
  // IMU factor spans both); a reset makes the keyframes queued before it obsolete. Offline the
  // link runs the job here and now, in measurement order, and removes nothing.
  std::lock_guard<std::recursive_mutex> lk(mu_);
  const bool keyframe = isKeyframeJob(job);
  const std::vector<BackendJob> removed = jobs_->push(std::move(job), isKeyframeJob);
  for (const BackendJob& d : removed) {
    if (isKeyframeJob(d)) {
      if (!keyframe) continue;  // superseded by a reset: not a loss worth reporting
      ++dropped_keyframes_;
      emit(d.frame.t_ns, fmt::format("keyframe at {} ns dropped: the back-end is still busy", d.frame.t_ns));
    } else {
      // Only when the queue is full of resets, i.e. the back-end is far behind a live input.
      emit(d.t_ns,
           fmt::format("back-end job at {} ns dropped: the real-time queue is full ({})", d.t_ns, d.why));
    }
  }
}

void BackendStage::runJob(BackendJob& job) {
  switch (job.kind) {
    case BackendJob::Kind::kKeyframe:
      finishKeyframe(job.frame, job.secondary, job.timing, job.t0);
      break;
    case BackendJob::Kind::kImuGap: {
      std::lock_guard<std::recursive_mutex> lk(mu_);
      odom_.stopDeadReckoning();  // dead reckoning cannot cross the gap
    }
      if (window_) {
        reset(job.t_ns, job.why, false);
      } else {
        init_frames_.clear();
        init_secondary_.clear();
        emit(job.t_ns, job.why + ": initialization restarts after it");
      }
      break;
    case BackendJob::Kind::kVisualOutage:
      if (window_ && odom_.currentSegment() == job.segment) reset(job.t_ns, job.why);
      break;
    case BackendJob::Kind::kPrimaryRestart:
      if (window_) {
        reset(job.t_ns, job.why);
      } else if (!init_frames_.empty()) {
        init_frames_.clear();
        emit(job.t_ns, job.why + ": initialization restarts");
      }
      break;
  }
}

void BackendStage::finishKeyframe(const FeatureFrame& frame, const std::vector<FeatureFrame>& secondary,
                                  KeyframeTiming& timing, std::chrono::steady_clock::time_point t0) {
  processKeyframe(frame, secondary, timing);
  std::lock_guard<std::recursive_mutex> lk(mu_);
  timing.total_ms = msSince(t0);  // real-time mode: includes the wait for the back-end
  if (on_timing_) {
    on_timing_(timing);
  } else {
    timings_.push_back(timing);
  }
  trimImuBuffer();
}

bool BackendStage::addLateSecondary(const std::vector<FeatureFrame>& secondary, Timestamp t_ns,
                                    Timestamp skip_t_ns) {
  for (const FeatureFrame& f : secondary) {
    if (f.t_ns == skip_t_ns) continue;
    if (auto n = window_->addObservations(f.t_ns, toObservations(f)); !n.ok()) {
      reset(t_ns, n.status().message());
      return false;
    }
  }
  return true;
}

void BackendStage::processKeyframe(const FeatureFrame& frame, const std::vector<FeatureFrame>& secondary,
                                   KeyframeTiming& timing) {
  if (!window_) {
    if (status_ == EstimatorStatus::kLost)
      setStatus(EstimatorStatus::kInitializing, frame.t_ns, "re-initializing");
    init_frames_.push_back(frame);
    while (static_cast<int>(init_frames_.size()) > options_.init_keyframes) init_frames_.pop_front();
    // The pseudo-keyframes of the initialization's keyframes join the window after it (5.3.4).
    for (const FeatureFrame& f : secondary) init_secondary_.push_back(f);
    while (!init_secondary_.empty() && init_secondary_.front().t_ns < init_frames_.front().t_ns)
      init_secondary_.pop_front();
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
  // Secondary cameras (Ch. 5): pseudo-keyframes of earlier keyframes join those keyframes, this
  // keyframe's own join its observations (synchronized: usually; asynchronous: at the next one).
  if (!addLateSecondary(secondary, frame.t_ns, frame.t_ns)) return;
  if (assembler_) window_->setParallaxCamera(frame.cam_id);  // the clock camera decides (5.3.5)
  std::vector<WindowObservation> obs = toObservations(frame);
  for (const FeatureFrame& f : secondary) {
    if (f.t_ns != frame.t_ns) continue;
    const std::vector<WindowObservation> more = toObservations(f);
    obs.insert(obs.end(), more.begin(), more.end());
  }
  if (Status s = window_->addKeyframe(guess, obs, std::move(*pre), frameTimeOffset(frame));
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
  if (options_.window.selection.record_features) {
    auto add = [&](const FeatureFrame& f) {
      if (f.landmark_cam >= 0) return;  // stereo matches are rays of the other camera's trails
      for (const FeatureObservation& o : f.features) {
        const bool sel = std::binary_search(summary->selected.begin(), summary->selected.end(),
                                            std::make_pair(f.cam_id, o.id));
        timing.selection.push_back({f.cam_id, o.id, o.px, sel});
      }
    };
    add(frame);
    for (const FeatureFrame& f : secondary) {
      if (f.t_ns == frame.t_ns && f.cam_id != frame.cam_id) add(f);
    }
    std::stable_sort(timing.selection.begin(), timing.selection.end(),
                     [](const SelectionFeature& a, const SelectionFeature& b) { return a.cam_id < b.cam_id; });
  }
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
  odom_.continueFrom(est);
  lk.unlock();
  const auto t_marg = std::chrono::steady_clock::now();
  if (auto m = window_->marginalize(); !m.ok())
    reset(frame.t_ns, "marginalization failed: " + m.status().message());
  timing.marginalize_ms = msSince(t_marg);
}

void BackendStage::publish(const NavState& est) {
  SourceState kf;
  kf.source = OdometrySource::kWindow;
  kf.x = est;
  if (auto c = window_->latestCovariance(); c.ok()) kf.covariance = std::move(*c);  // before the lock
  std::lock_guard<std::recursive_mutex> lk(mu_);
  if (odom_.needsAngularRate()) kf.omega_i = angularRate(est.t_ns, est.b_w);
  if (options_.window.calibration.any()) {  // the full-state output (issue 12), as keepCalibration left it
    auto c = std::make_shared<CalibrationOutput>();
    c->cameras = calibration_;
    for (auto& cam : c->cameras) cam.T_ic = rig_.imu.T_bi * cam.T_ic;  // body frame, as calibration()
    c->acc_scale = acc_scale_;
    c->acc_scale_sigma = acc_scale_sigma_;
    c->imu_intrinsics = imu_intrinsics_;
    kf.calibration = std::move(c);
  }
  latest_b_w_ = est.b_w;
  odom_.publishKeyframe(std::move(kf), status_);
}

void BackendStage::reset(Timestamp t_ns, const std::string& why, bool imu_continuous) {
  std::lock_guard<std::recursive_mutex> lk(mu_);
  ++resets_;
  window_.reset();
  tracking_ = false;
  latest_b_w_.setZero();
  init_frames_.clear();
  init_secondary_.clear();
  stereo_ready_.clear();
  if (assembler_) assembler_->clearKeyframes();
  bad_reprojection_solves_ = 0;
  pending_.reset();
  odom_.endSegment(t_ns, why, imu_continuous);
  emit(t_ns, "reset: " + why);
  setStatus(EstimatorStatus::kLost, t_ns, "no odometry until re-initialized");
}

Eigen::Vector3d BackendStage::angularRate(Timestamp t_ns, const Eigen::Vector3d& b_w) const {
  if (imu_.empty()) return Eigen::Vector3d::Zero();
  auto it = std::lower_bound(imu_.begin(), imu_.end(), t_ns,
                             [](const ImuSample& s, Timestamp t) { return s.t_ns < t; });
  Eigen::Vector3d gyro;
  if (it == imu_.end()) {
    gyro = imu_.back().gyro;
  } else if (it == imu_.begin() || it->t_ns == t_ns) {
    gyro = it->gyro;
  } else {
    const ImuSample& a = *(it - 1);
    const double f = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(it->t_ns - a.t_ns);
    gyro = (1.0 - f) * a.gyro + f * it->gyro;
  }
  return correctGyro(options_.imu.L_w, gyro, b_w);
}

std::vector<CameraCalibrationEstimate> BackendStage::calibration() const {
  std::lock_guard<std::recursive_mutex> lk(mu_);
  std::vector<CameraCalibrationEstimate> out = calibration_;
  for (auto& c : out) c.T_ic = rig_.imu.T_bi * c.T_ic;
  return out;
}

Eigen::Vector3d BackendStage::accScale() const {
  std::lock_guard<std::recursive_mutex> lk(mu_);
  return acc_scale_;
}

ImuIntrinsicsEstimate BackendStage::imuIntrinsics() const {
  std::lock_guard<std::recursive_mutex> lk(mu_);
  return imu_intrinsics_;
}

void BackendStage::keepCalibration() {
  if (!options_.window.calibration.any() || !window_) return;
  std::lock_guard<std::recursive_mutex> lk(mu_);  // frameStep reads it (real-time: another thread)
  for (size_t cam = 0; cam < calibration_.size(); ++cam)
    calibration_[cam] = window_->calibration(static_cast<int>(cam));
  acc_scale_ = window_->accScale();
  acc_scale_sigma_ = window_->accScaleSigma();
  imu_intrinsics_ = window_->imuIntrinsics();
}

std::optional<double> BackendStage::frameTimeOffset(const FeatureFrame& /*frame*/) const {
  // The offset frameStep placed the keyframe with: the current estimate (it changes only in
  // processKeyframe, after the keyframe was added; real-time mode may have placed it one
  // optimization earlier, a difference below the estimate's own uncertainty).
  if (!options_.window.calibration.estimate_time_offset) return std::nullopt;
  std::lock_guard<std::recursive_mutex> lk(mu_);
  return calibration_[static_cast<size_t>(options_.master_camera)].time_offset_s;
}

std::vector<WindowObservation> BackendStage::toObservations(const FeatureFrame& f) const {
  std::vector<WindowObservation> out;
  out.reserve(f.features.size());
  // A track's first frame has no velocity (E.16 needs two frames): NaN tells the window to take
  // it from the trail's next keyframe observation instead of treating it as zero.
  const Eigen::Vector2d unknown = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  // Pose interpolation (App. F): the observations' time relative to the keyframe's.
  const double dt_s = f.observed_ns ? toSec(*f.observed_ns - f.t_ns) : 0.0;
  for (const auto& o : f.features)
    out.push_back(
        {f.cam_id, o.id, o.xn, o.age > 1 ? o.velocity : unknown, f.landmark_cam, dt_s, o.interpolation_error_xn,
         o.quality});
  return out;
}

void BackendStage::trimImuBuffer() {
  // Keep what the window (or the initialization window) can still need, plus one second.
  Timestamp needed = last_image_t_.value_or(0);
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
