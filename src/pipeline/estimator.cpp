#include "msvio/pipeline/estimator.h"

#include <chrono>
#include <cmath>

#include <fmt/format.h>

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

Result<std::unique_ptr<Estimator>> Estimator::create(const EstimatorOptions& options,
                                                     const std::vector<CameraCalibration>& cameras) {
  if (Status s = validateOptions(options); !s.ok()) return s;
  if (options.master_camera >= static_cast<int>(cameras.size())) {
    return Status::Errorf("estimator: master camera {} but the rig has {} cameras", options.master_camera,
                          cameras.size());
  }
  auto cam = Camera::create(cameras[options.master_camera]);
  if (!cam.ok()) return cam.status();
  auto tracker = FeatureTracker::create(options.frontend, *cam, options.master_camera);
  if (!tracker.ok()) return tracker.status();
  auto selector = KeyframeSelector::create(options.keyframes, cam->calibration().fx);
  if (!selector.ok()) return selector.status();
  return std::unique_ptr<Estimator>(
      new Estimator(options, cameras, std::move(*cam), std::move(*tracker), std::move(*selector)));
}

Estimator::Estimator(const EstimatorOptions& options, std::vector<CameraCalibration> cameras, Camera master,
                     FeatureTracker tracker, KeyframeSelector selector)
    : options_(options),
      cameras_(std::move(cameras)),
      master_(std::move(master)),
      tracker_(std::move(tracker)),
      selector_(std::move(selector)),
      propagator_(options.imu) {}

Estimator::~Estimator() = default;

void Estimator::setStatus(EstimatorStatus s, Timestamp t_ns, const std::string& why) {
  if (s != status_ && on_event_) on_event_(t_ns, fmt::format("{} -> {}: {}", toString(status_), toString(s), why));
  status_ = s;
}

Status Estimator::addImu(const ImuSample& s) {
  if (!s.acc.allFinite() || !s.gyro.allFinite()) {
    return Status::Errorf("IMU sample at {} ns is not finite: ignored", s.t_ns);
  }
  if (!imu_.empty() && s.t_ns <= imu_.back().t_ns) {
    return Status::Errorf("IMU sample at {} ns is not after the previous one ({} ns): ignored", s.t_ns,
                          imu_.back().t_ns);
  }
  imu_.push_back(s);
  const bool propagated = propagator_.addSample(s).ok();
  if (propagated && on_imu_ && status_ == EstimatorStatus::kTracking && propagator_.hasState()) {
    OdometryOutput out;
    out.t_ns = s.t_ns;
    out.state = propagator_.latest();
    out.status = status_;
    on_imu_(out);
  }
  return Status::Ok();
}

std::vector<WindowObservation> Estimator::toObservations(const FeatureFrame& f) const {
  std::vector<WindowObservation> out;
  out.reserve(f.features.size());
  for (const auto& o : f.features) out.push_back({f.cam_id, o.id, o.xn});
  return out;
}

Status Estimator::addImage(const ImageFrame& frame) {
  if (frame.cam_id != options_.master_camera) return Status::Ok();  // secondary cameras: later (Ch. 5)
  if (last_image_t_ && frame.t_ns <= *last_image_t_) {
    return Status::Errorf("image at {} ns is not after the previous one ({} ns): ignored", frame.t_ns, *last_image_t_);
  }
  if (imu_.empty() || imu_.front().t_ns > frame.t_ns) {
    return Status::Errorf("image at {} ns precedes the IMU stream: ignored", frame.t_ns);
  }
  const auto t0 = std::chrono::steady_clock::now();
  // Gyro-predicted camera rotation since the previous image (eq. 3.1-3.2), when IMU covers it.
  std::optional<Eigen::Matrix3d> R_ck_ck1;
  if (last_image_t_ && imu_.back().t_ns >= frame.t_ns) {
    const Eigen::Vector3d b_w = window_ ? window_->latest().b_w : Eigen::Vector3d::Zero();
    if (auto q = integrateGyro(imu_, *last_image_t_, frame.t_ns, b_w); q.ok()) {
      R_ck_ck1 = cameraRelativeRotation(master_.calibration().T_bc.R(), *q);
    }
  }
  auto features = tracker_.process(frame.t_ns, frame.image, R_ck_ck1);
  if (!features.ok()) return features.status();
  last_image_t_ = frame.t_ns;
  auto decision = selector_.decide(*features);
  if (!decision.ok()) return decision.status();
  if (!decision->is_keyframe) return Status::Ok();
  if (imu_.back().t_ns < frame.t_ns) {
    return Status::Errorf("keyframe at {} ns is not covered by IMU samples yet (last {} ns): skipped", frame.t_ns,
                          imu_.back().t_ns);
  }
  KeyframeTiming timing;
  timing.t_ns = frame.t_ns;
  timing.frontend_ms = msSince(t0);
  processKeyframe(*features, timing);
  timing.total_ms = msSince(t0);
  timings_.push_back(timing);
  trimImuBuffer();
  return Status::Ok();
}

void Estimator::processKeyframe(const FeatureFrame& frame, KeyframeTiming& timing) {
  if (!window_) {
    init_frames_.push_back(frame);
    while (static_cast<int>(init_frames_.size()) > options_.init_keyframes) init_frames_.pop_front();
    if (static_cast<int>(init_frames_.size()) == options_.init_keyframes) tryInitialize(timing);
    return;
  }
  const NavState last = window_->latest();
  auto pre = Preintegrator::fromBuffer(options_.imu, imu_, last.t_ns, frame.t_ns, last.b_a, last.b_w);
  if (!pre.ok()) {
    reset(frame.t_ns, "cannot preintegrate to the new keyframe: " + pre.status().message());
    return;
  }
  const NavState guess = predict(last, *pre, options_.imu.gravity_magnitude);
  if (Status s = window_->addKeyframe(guess, toObservations(frame), std::move(*pre)); !s.ok()) {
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
  timing.reprojection_rms_px = summary->reprojection_rms_px;
  const NavState est = window_->latest();
  std::string why;
  if (checkFailure(guess, est, *summary, why)) {
    reset(frame.t_ns, "failure detected: " + why);
    return;
  }
  OdometryOutput out;
  out.t_ns = est.t_ns;
  out.state = est;
  if (auto cov = window_->latestCovariance(); cov.ok()) out.covariance = *cov;
  out.status = status_;
  if (on_keyframe_) on_keyframe_(out);
  (void)propagator_.setState(est);
  const auto t_marg = std::chrono::steady_clock::now();
  if (auto m = window_->marginalize(); !m.ok()) reset(frame.t_ns, "marginalization failed: " + m.status().message());
  timing.marginalize_ms = msSince(t_marg);
}

void Estimator::tryInitialize(KeyframeTiming& timing) {
  ++init_attempts_;
  std::vector<InitKeyframe> kfs;
  std::vector<Preintegrator> pre;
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
  const Pose& T_bc = cameras_[options_.master_camera].T_bc;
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
  if (Status s = window_->initialize(r.states, obs, std::move(pre), r.landmarks_w); !s.ok()) {
    reset(t, "window initialization failed: " + s.message());
    return;
  }
  const auto t_opt = std::chrono::steady_clock::now();
  auto summary = window_->optimize();
  timing.optimize_ms = msSince(t_opt);
  if (!summary.ok() || summary->num_features < options_.failure.min_tracked_features ||
      summary->reprojection_rms_px > options_.failure.max_reprojection_rms_px) {
    // The alignment can produce a metric solution that the full window then rejects (e.g. an
    // implausible scale puts every depth out of range): treat it as a failed attempt and retry.
    const std::string why = summary.ok() ? fmt::format("initial window solve kept {} features at {:.2f} px RMS",
                                                       summary->num_features, summary->reprojection_rms_px)
                                         : summary.status().message();
    window_.reset();
    setStatus(EstimatorStatus::kInitializing, t, "initialization rejected: " + why);
    if (on_event_) on_event_(t, "initialization rejected: " + why);
    init_frames_.pop_front();
    return;
  }
  init_frames_.clear();
  setStatus(EstimatorStatus::kTracking, t, r.message);
  bad_reprojection_solves_ = 0;
  const NavState est = window_->latest();
  OdometryOutput out;
  out.t_ns = est.t_ns;
  out.state = est;
  if (auto cov = window_->latestCovariance(); cov.ok()) out.covariance = *cov;
  out.status = status_;
  if (on_keyframe_) on_keyframe_(out);
  propagator_ = ImuPropagator(options_.imu);
  for (const auto& s : imu_) {
    if (s.t_ns >= est.t_ns) (void)propagator_.addSample(s);
  }
  (void)propagator_.setState(est);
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

void Estimator::reset(Timestamp t_ns, const std::string& why) {
  ++resets_;
  window_.reset();
  init_frames_.clear();
  bad_reprojection_solves_ = 0;
  propagator_ = ImuPropagator(options_.imu);
  if (on_event_) on_event_(t_ns, "reset: " + why);
  status_ = EstimatorStatus::kLost;
  setStatus(EstimatorStatus::kInitializing, t_ns, "re-initializing");
}

void Estimator::trimImuBuffer() {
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
