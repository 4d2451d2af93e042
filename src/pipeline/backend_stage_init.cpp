// The back-end stage's initialization (thesis 3.7: SfM, gyro bias, velocity/gravity/scale, level
// frame, then the first window solve and its acceptance) and the failure checks after every
// optimization (4.4, Table 4.2). The rest of the stage: backend_stage.cpp.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "msvio/core/so3.h"
#include "msvio/pipeline/backend_stage.h"
#include "msvio/selection/trail_selectors.h"

namespace msvio {
namespace {

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

void BackendStage::tryInitialize(KeyframeTiming& timing) {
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
  // The camera of the keyframes: the master's, or the one that took the keyframe clock over.
  const int cam = init_frames_.back().cam_id;
  const Pose T_bc = calibration_[static_cast<size_t>(cam)].T_ic;  // the current estimate
  const double fx = cam == options_.master_camera ? master_fx_ : cameras_[static_cast<size_t>(cam)].fx;
  InitResult r = initialize(kfs, pre, T_bc, fx, options_.init);
  // Synchronized stereo (5.1.1): without motion the baseline gives the scale, so a window at rest
  // is initialized as it is instead of waiting for motion (initializeAtRest).
  const StereoMatcherOptions& stereo = options_.multicamera.stereo;
  bool at_rest = false;
  if (!r.success && r.failure == InitFailure::kNotEnoughExcitation && stereo.enabled &&
      cam == options_.master_camera) {
    InitResult rest = initializeAtRest(kfs, pre, fx, options_.init);
    if (rest.success) {
      r = std::move(rest);
      at_rest = true;
    } else {
      r.message += "; " + rest.message;
    }
  }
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
  if (at_rest) {
    // Only the metric part of the window: the master's features with a stereo ray, and the rays
    // (the others, one ray seen from one place, have no depth; they start trails later).
    for (size_t k = 0; k < init_frames_.size(); ++k) {
      const Timestamp t_k = init_frames_[k].t_ns;
      std::vector<WindowObservation> rays;
      for (const FeatureFrame& f : init_secondary_) {
        if (f.t_ns != t_k || f.landmark_cam != options_.master_camera) continue;
        const std::vector<WindowObservation> more = toObservations(f);
        rays.insert(rays.end(), more.begin(), more.end());
      }
      std::vector<WindowObservation> kept;
      for (const WindowObservation& o : obs[k]) {
        const bool matched = std::any_of(rays.begin(), rays.end(), [&](const WindowObservation& ray) {
          return ray.feature_id == o.feature_id;
        });
        if (matched) kept.push_back(o);
      }
      kept.insert(kept.end(), rays.begin(), rays.end());
      obs[k] = std::move(kept);
    }
  }
  window_ = std::make_unique<SlidingWindow>(options_.window, options_.imu, cameras_);
  window_->setTrailSelector(selection::makeTrailSelector(options_.window, cameras_, predictor_));  // window.selection
  if (assembler_) window_->setParallaxCamera(cam);  // marginalization: the master camera's parallax (5.3.5)
  // The calibration estimated so far carries over a re-initialization (it is not motion state).
  for (size_t cam = 0; cam < calibration_.size(); ++cam)
    (void)window_->setCalibration(static_cast<int>(cam), calibration_[cam]);
  (void)window_->setAccScale(acc_scale_);
  if (options_.window.calibration.estimatesFullIntrinsics()) (void)window_->setImuIntrinsics(imu_intrinsics_);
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
  // (At rest there is no SfM solution the window could conflict with.)
  const bool rms_conflict = !at_rest && summary.ok() && summary->reprojection_rms_px > max_init_rms;
  if (!summary.ok() || summary->num_features < options_.failure.min_tracked_features ||
      summary->reprojection_rms_px > options_.failure.max_reprojection_rms_px ||
      b_a0 > options_.failure.max_init_acc_bias || rms_conflict) {
    // The alignment can produce a metric solution that the full window then rejects (e.g. an
    // implausible scale puts every depth out of range, or a tilted gravity is absorbed into the
    // accelerometer bias): treat it as a failed attempt and retry with the next window.
    const std::string why =
        !summary.ok() ? summary.status().message()
        : b_a0 > options_.failure.max_init_acc_bias
            ? fmt::format(
                  "initial window solve needs a horizontal accelerometer bias of {:.3f} m/s^2 > "
                  "max_init_acc_bias {:.3f} (as large as a {:.1f} deg gravity-direction error: not "
                  "separated from the bias yet)",
                  b_a0, options_.failure.max_init_acc_bias,
                  std::atan2(b_a0, options_.imu.gravity_magnitude) * 180.0 / M_PI)
        : rms_conflict
            ? fmt::format(
                  "initial window solve reprojects at {:.2f} px RMS, more than {:.2f} px ({:.1f} x the SfM "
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
  // The secondary cameras' pseudo-keyframes of the initialization's keyframes: their trails are
  // triangulated from the initialized poses at the next optimization (5.3.4).
  const std::deque<FeatureFrame> secondary = std::move(init_secondary_);
  init_secondary_.clear();
  for (const FeatureFrame& f : secondary) {
    if (auto n = window_->addObservations(f.t_ns, toObservations(f)); !n.ok()) {
      reset(t, n.status().message());
      return;
    }
  }
  keepCalibration();
  const NavState est = window_->latest();
  setStatus(
      EstimatorStatus::kTracking, t,
      fmt::format("{}; window solve: {} features, {:.2f} px RMS, |b_a| {:.3f} m/s^2 ({:.3f} horizontal), "
                  "|b_w| {:.4f} rad/s",
                  r.message, summary->num_features, summary->reprojection_rms_px, est.b_a.norm(), b_a0,
                  est.b_w.norm()));
  bad_reprojection_solves_ = 0;
  lk.lock();
  tracking_ = true;
  starved_since_.reset();
  // A new tracking segment: the odometry manager restarts its propagation from the first state
  // and chains the segment onto the odometry before it (4.4.2).
  SourceState first;
  first.source = OdometrySource::kWindow;
  first.x = est;
  odom_.beginSegment(first, imu_);
  lk.unlock();
  publish(est);  // computes the covariance before it takes the lock
  (void)window_->marginalize();
}

bool BackendStage::checkFailure(const NavState& guess, const NavState& est, const WindowSolveSummary& s,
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
    bad_reprojection_solves_ =
        s.reprojection_rms_px > f.max_reprojection_rms_px ? bad_reprojection_solves_ + 1 : 0;
    if (bad_reprojection_solves_ >= f.max_bad_reprojection_solves) {
      why = fmt::format("reprojection RMS above {:.1f} px for {} solves", f.max_reprojection_rms_px,
                        bad_reprojection_solves_);
    }
  }
  return !why.empty();
}

}  // namespace msvio
