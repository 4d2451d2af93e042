// SlidingWindow: keyframes, trails and their triangulation, optimize(), and two-way
// marginalization (3.6). The problem build, solves and covariance: sliding_window_solve.cpp.
#include "msvio/backend/sliding_window.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include <ceres/ceres.h>

#include "msvio/backend/factors/anchored_reprojection_factor.h"
#include "msvio/backend/factors/bias_prior.h"
#include "msvio/backend/factors/first_estimate.h"
#include "msvio/backend/factors/imu_factor.h"
#include "msvio/backend/factors/reprojection_factor.h"
#include "msvio/backend/window_solver.h"  // complete type for ~SlidingWindow
#include "msvio/core/so3.h"
#include "sliding_window_internal.h"

namespace msvio {

SlidingWindow::SlidingWindow(const SlidingWindowOptions& options, const ImuOptions& imu_options,
                             std::vector<CameraCalibration> cameras)
    : options_(options),
      imu_options_(imu_options),
      cameras_(std::move(cameras)),
      selector_(std::make_unique<LongestTrailsFirst>()),
      anchored_bearing_(options.landmark_model == LandmarkModel::kAnchoredBearing) {
  // The window's own preintegrations (merged at a marginalization) carry the intrinsics Jacobian
  // its IMU factors need (App. B.3), and only that one.
  imu_options_.intrinsics_jacobians = options_.calibration.imu_intrinsics;
  // The calibration starts at the rig's values (setCalibration() may replace them).
  calib_.resize(cameras_.size());
  for (size_t cam = 0; cam < cameras_.size(); ++cam) {
    (void)setCalibration(static_cast<int>(cam), {cameras_[cam].T_bc, toSec(cameras_[cam].time_offset_ns)});
  }
}

namespace {

/// A synchronized stereo match (5.1.1): another camera's ray of the landmark camera's trail.
bool isCrossObservation(const WindowObservation& o) {
  return o.landmark_cam >= 0 && o.landmark_cam != o.cam_id;
}

/// An observation made away from its keyframe's time (App. F) is usable only where the
/// interpolated reprojection factor is: the Ceres solver (the native one takes two poses per
/// landmark residual) and no online calibration (its factors hold one keyframe pose each). Taken
/// at a fixed offset of its keyframe's pose (observation_pose_from_imu), it is an ordinary
/// reprojection factor with a shifted extrinsic: both solvers, still no online calibration.
Status checkObservationTime(const WindowObservation& o, const SlidingWindowOptions& options) {
  if (o.dt_s == 0.0) return Status::Ok();
  if (!std::isfinite(o.dt_s) || std::abs(o.dt_s) > 1.0) {
    return Status::Errorf("SlidingWindow: observation of camera {} feature {} is {} s from its keyframe", o.cam_id,
                          o.feature_id, o.dt_s);
  }
  if (options.calibration.estimate_extrinsics || options.calibration.estimate_time_offset) {
    return Status::Error(
        "SlidingWindow: observations away from their keyframe's time (App. F pose interpolation, or "
        "propagated with the IMU) need no camera calibration online (extrinsics, time offset)");
  }
  if (!options.observation_pose_from_imu && options.solver != WindowSolverType::kCeres) {
    return Status::Error("SlidingWindow: pose-interpolated observations (App. F) need window.solver: ceres");
  }
  return Status::Ok();
}

/// [p, q] (7 values, q x y z w) of T into out; returns out.
const double* toPoseArray(const Pose& T, double* out) {
  Eigen::Map<Eigen::Vector3d>{out} = T.p;
  Eigen::Map<Eigen::Quaterniond>{out + 3} = T.q;
  return out;
}

}  // namespace

void SlidingWindow::storeObservation(Keyframe& kf, const TrailKey& key, const WindowObservation& o) const {
  kf.obs[key] = o.xn;
  if (o.dt_s != 0.0) kf.obs_dt[key] = o.dt_s;
  if (o.sigma_xn > 0.0 && std::isfinite(o.sigma_xn)) kf.obs_sigma[key] = o.sigma_xn;
  if (options_.calibration.estimate_time_offset && o.velocity.allFinite()) kf.velocity[key] = o.velocity;
}

void SlidingWindow::addQuality(Trail& t, const WindowObservation& o) {
  if (!(o.quality > 0.0) || !std::isfinite(o.quality)) return;
  t.quality_sum += o.quality;
  ++t.quality_count;
}

bool SlidingWindow::addCrossObservation(Keyframe& kf, const WindowObservation& o) {
  const TrailKey key(o.landmark_cam, o.feature_id);
  // Only a ray of a trail the keyframe observes with the landmark camera (the anchor's or a later
  // observer's): the match was made from that camera's feature.
  if (kf.obs.count(key) == 0 || kf.cross.count(key) > 0) return false;
  kf.cross[key] = {o.cam_id, o.xn};
  trails_.at(key).in_last_solve = false;
  return true;
}

bool SlidingWindow::hasTrail(int cam_id, int64_t feature_id) const {
  return trails_.count(TrailKey(cam_id, feature_id)) > 0;
}

void SlidingWindow::setLandmark(Trail& trail, const Eigen::Vector3d& p_ci) const {
  // The thesis' model keeps the anchor observation as the bearing (3.136); the anchored-bearing
  // model starts from the point's own bearing.
  const Eigen::Vector2d& h = trail.observers.front()->obs.at(TrailKey(trail.cam_id, trail.id));
  const Eigen::Vector2d xy = anchored_bearing_ ? Eigen::Vector2d(p_ci.head<2>() / p_ci.z()) : h;
  trail.lm[0] = xy.x();
  trail.lm[1] = xy.y();
  trail.lm[2] = 1.0 / p_ci.z();
  trail.has_landmark = true;
}

SlidingWindow::~SlidingWindow() = default;

NavState SlidingWindow::state(size_t k) const {
  const Keyframe& kf = *keyframes_.at(k);
  NavState x;
  x.t_ns = kf.t_ns;
  const Pose T = kf.T_wb();
  x.p = T.p;
  x.q = T.q;
  x.v = Eigen::Map<const Eigen::Vector3d>(kf.sb);
  x.b_a = Eigen::Map<const Eigen::Vector3d>(kf.sb + 3);
  x.b_w = Eigen::Map<const Eigen::Vector3d>(kf.sb + 6);
  return x;
}

int SlidingWindow::numTrackedFeatures() const {
  int n = 0;
  for (const auto& [key, t] : trails_) n += t.has_landmark ? 1 : 0;
  return n;
}

std::map<int64_t, Eigen::Vector3d> SlidingWindow::landmarks() const {
  std::map<int64_t, Eigen::Vector3d> out;
  for (const auto& [key, t] : trails_) {
    if (!t.has_landmark || t.observers.empty()) continue;
    const Keyframe* a = t.observers.front();
    const Pose T_wc = observationPose(*a, key) * extrinsic(t.cam_id);
    out[key.second] = T_wc * t.anchorPoint();
  }
  return out;
}

Status SlidingWindow::initialize(const std::vector<NavState>& states,
                                 const std::vector<std::vector<WindowObservation>>& obs,
                                 std::vector<Preintegrator> imu_between,
                                 const std::map<int64_t, Eigen::Vector3d>& landmarks_w) {
  if (Status s = validateOptions(options_); !s.ok()) return s;
  if (states.size() < 2 || obs.size() != states.size() || imu_between.size() + 1 != states.size()) {
    return Status::Errorf("SlidingWindow::initialize: {} states, {} observation sets, {} preintegrations",
                          states.size(), obs.size(), imu_between.size());
  }
  keyframes_.clear();
  trails_.clear();
  priors_.clear();
  gauge_pose_.reset();
  // The bias prior is centred on the initializer's biases (bias_prior.h).
  bias_prior_acc_ = states.front().b_a;
  bias_prior_gyro_ = states.front().b_w;
  for (size_t k = 0; k < states.size(); ++k) {
    std::optional<Preintegrator> pre;
    if (k > 0) pre = std::move(imu_between[k - 1]);
    if (Status s = addKeyframe(states[k], obs[k], std::move(pre)); !s.ok()) return s;
  }
  gauge_kf_ = options_.gauge.keyframe == GaugeKeyframe::kNewest ? keyframes_.back().get() : keyframes_.front().get();
  for (auto& [key, trail] : trails_) {
    auto it = landmarks_w.find(key.second);
    const Keyframe* a = trail.observers.front();
    if (it != landmarks_w.end()) {
      const Pose T_cw = (observationPose(*a, key) * extrinsic(trail.cam_id)).inverse();
      const Eigen::Vector3d p_ci = T_cw * it->second;
      if (p_ci.z() > options_.min_depth_m && p_ci.z() < options_.max_depth_m) {
        setLandmark(trail, p_ci);
        continue;
      }
    }
    triangulate(trail);
  }
  return Status::Ok();
}

Status SlidingWindow::addKeyframe(const NavState& guess, const std::vector<WindowObservation>& obs,
                                  std::optional<Preintegrator> imu_from_prev, std::optional<double> time_offset_s) {
  if (!keyframes_.empty() && guess.t_ns <= keyframes_.back()->t_ns) {
    return Status::Errorf("SlidingWindow: keyframe at {} ns is not after the newest ({} ns)", guess.t_ns,
                          keyframes_.back()->t_ns);
  }
  if (!keyframes_.empty() && !imu_from_prev) {
    return Status::Error("SlidingWindow: a keyframe after the first needs its preintegration");
  }
  // A preintegration made without the intrinsics Jacobian this window estimates gets it here (a
  // re-integration; the estimator's preintegrations already have it: Estimator::create).
  if (imu_from_prev) imu_from_prev->setIntrinsicsJacobians(options_.calibration.imu_intrinsics);
  auto kf = std::make_unique<Keyframe>();
  kf->setState(guess);
  kf->imu_from_prev = std::move(imu_from_prev);
  kf->time_offset_s = time_offset_s ? *time_offset_s : calib_.front().time_offset_s[0];
  for (const auto& o : obs) {
    if (o.cam_id < 0 || o.cam_id >= static_cast<int>(cameras_.size()) ||
        o.landmark_cam >= static_cast<int>(cameras_.size())) {
      return Status::Errorf("SlidingWindow: observation of unknown camera {} (landmark camera {})", o.cam_id,
                            o.landmark_cam);
    }
    if (!o.xn.allFinite() || isCrossObservation(o)) continue;  // stereo matches below, once the trails exist
    if (Status st = checkObservationTime(o, options_); !st.ok()) return st;
    const TrailKey key(o.cam_id, o.feature_id);
    storeObservation(*kf, key, o);
    Trail& t = trails_[key];
    t.cam_id = o.cam_id;
    t.id = o.feature_id;
    t.observers.push_back(kf.get());
    t.in_last_solve = false;  // the new observation has not been through a solve
    addQuality(t, o);
    fillMissingVelocities(t);
  }
  for (const auto& o : obs) {
    if (o.xn.allFinite() && isCrossObservation(o)) addCrossObservation(*kf, o);
  }
  keyframes_.push_back(std::move(kf));
  return Status::Ok();
}

Result<int> SlidingWindow::addObservations(Timestamp t_ns, const std::vector<WindowObservation>& obs) {
  size_t k = 0;
  while (k < keyframes_.size() && keyframes_[k]->t_ns != t_ns) ++k;
  if (k == keyframes_.size()) return 0;  // marginalized or dropped meanwhile
  Keyframe* kf = keyframes_[k].get();
  int added = 0;
  for (const auto& o : obs) {
    if (o.cam_id < 0 || o.cam_id >= static_cast<int>(cameras_.size()) ||
        o.landmark_cam >= static_cast<int>(cameras_.size())) {
      return Status::Errorf("SlidingWindow: observation of unknown camera {} (landmark camera {})", o.cam_id,
                            o.landmark_cam);
    }
    if (!o.xn.allFinite()) continue;
    if (isCrossObservation(o)) {
      added += addCrossObservation(*kf, o) ? 1 : 0;
      continue;
    }
    if (Status st = checkObservationTime(o, options_); !st.ok()) return st;
    const TrailKey key(o.cam_id, o.feature_id);
    if (kf->obs.count(key) > 0) continue;
    auto it = trails_.find(key);
    if (it != trails_.end()) {
      Trail& t = it->second;
      // Observers stay in window order; a new anchor would invalidate the trail's landmark.
      if (!t.observers.empty() && indexOf(t.observers.front()) > k) continue;
      auto pos = t.observers.begin();
      while (pos != t.observers.end() && indexOf(*pos) < k) ++pos;
      t.observers.insert(pos, kf);
      t.in_last_solve = false;
    } else {
      Trail& t = trails_[key];
      t.cam_id = o.cam_id;
      t.id = o.feature_id;
      t.observers.push_back(kf);
    }
    storeObservation(*kf, key, o);
    addQuality(trails_.at(key), o);
    fillMissingVelocities(trails_.at(key));
    ++added;
  }
  return added;
}

void SlidingWindow::fillMissingVelocities(const Trail& trail) {
  // An observation without its image-plane velocity (a track's first frame) would be compared at
  // its keyframe's time whatever the offset estimate d (E.19 with v = 0): such observations pull d
  // back to the value their keyframes were placed with, and on a rig whose nominal offset is 3 ms
  // off the estimate stalled a third of the way (docs/backend.md). The forward difference to the
  // trail's neighbouring keyframe observation is the velocity averaged over one keyframe interval:
  // first order in d like E.16 itself.
  if (!options_.calibration.estimate_time_offset || trail.observers.size() < 2) return;
  const TrailKey key(trail.cam_id, trail.id);
  for (size_t i = 0; i < trail.observers.size(); ++i) {
    Keyframe* kf = trail.observers[i];
    if (kf->velocity.count(key) > 0) continue;
    const Keyframe* other = trail.observers[i + 1 < trail.observers.size() ? i + 1 : i - 1];
    const double dt = toSec(other->t_ns - kf->t_ns);
    kf->velocity[key] = (other->obs.at(key) - kf->obs.at(key)) / dt;
  }
}

bool SlidingWindow::triangulate(Trail& trail) const {
  // Multi-view DLT in the anchor camera's frame: each observation x_j of camera pose T_{c_j c_a}
  // gives two rows of x (P_3 X) − P_1 X = 0, y (P_3 X) − P_2 X = 0 (X in the anchor camera).
  // A second pass without the observations that reproject beyond triangulation_threshold_px keeps
  // gross outliers from corrupting the initial depth; an outlying anchor rejects the trail.
  trail.has_landmark = false;
  const TrailKey key(trail.cam_id, trail.id);
  const Pose T_ic = extrinsic(trail.cam_id);
  const Keyframe* anchor = trail.observers.empty() ? nullptr : trail.observers.front();
  // Synchronized stereo at the anchor (5.1.1): the baseline gives the depth at once, from the
  // calibrated extrinsics alone, when its two rays are far enough apart to fix it.
  if (anchor != nullptr) {
    if (const auto c = anchor->cross.find(key); c != anchor->cross.end()) {
      const Pose T_2a = extrinsic(c->second.cam).inverse() * T_ic;
      const Eigen::Vector2d& h = anchor->obs.at(key);
      const Eigen::Vector3d f_a = Eigen::Vector3d(h.x(), h.y(), 1.0).normalized();
      const Eigen::Vector3d f_2 =
          T_2a.R().transpose() * Eigen::Vector3d(c->second.xn.x(), c->second.xn.y(), 1.0);
      const double angle = std::acos(std::clamp(f_a.dot(f_2.normalized()), -1.0, 1.0));
      if (angle >= options_.stereo_min_parallax_deg * M_PI / 180.0) {
        const std::vector<TriangulationView> pair = {{Pose(), h, cameras_[trail.cam_id].fx},
                                                     {T_2a, c->second.xn, cameras_[c->second.cam].fx}};
        Eigen::Vector3d p_a;
        if (triangulateViews(pair, p_a)) {
          setLandmark(trail, p_a);
          return true;
        }
      }
    }
  }
  // Otherwise over the trail's keyframes (with their stereo rays): it needs two keyframes.
  const size_t n = trail.observers.size();
  if (n < 2) return false;
  const Pose T_wa = observationPose(*anchor, key) * T_ic;
  std::vector<TriangulationView> views;
  views.reserve(2 * n);
  for (size_t j = 0; j < n; ++j) {
    const Keyframe* kf = trail.observers[j];
    const Pose T_wj = observationPose(*kf, key);
    views.push_back({(T_wj * T_ic).inverse() * T_wa, kf->obs.at(key), cameras_[trail.cam_id].fx});
    if (const auto c = kf->cross.find(key); c != kf->cross.end()) {
      views.push_back(
          {(T_wj * extrinsic(c->second.cam)).inverse() * T_wa, c->second.xn, cameras_[c->second.cam].fx});
    }
  }
  Eigen::Vector3d p_a;
  if (!triangulateViews(views, p_a)) return false;
  setLandmark(trail, p_a);
  return true;
}

bool SlidingWindow::triangulateViews(const std::vector<TriangulationView>& views,
                                     Eigen::Vector3d& p_a) const {
  // Multi-view DLT in the anchor camera's frame (views[0] is the anchor observation).
  const size_t n = views.size();
  std::vector<char> use(n, 1);
  for (int pass = 0; pass < 2; ++pass) {
    int rows = 0;
    Eigen::MatrixXd A(2 * n, 4);
    for (size_t j = 0; j < n; ++j) {
      if (!use[j]) continue;
      Eigen::Matrix<double, 3, 4> P;
      P.leftCols<3>() = views[j].T_ja.R();
      P.col(3) = views[j].T_ja.p;
      const Eigen::Vector2d& x = views[j].xn;
      A.row(rows++) = x.x() * P.row(2) - P.row(0);
      A.row(rows++) = x.y() * P.row(2) - P.row(1);
    }
    if (rows < 4) return false;
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A.topRows(rows), Eigen::ComputeFullV);
    const Eigen::Vector4d X = svd.matrixV().col(3);
    if (std::abs(X(3)) < 1e-12) return false;
    p_a = X.head<3>() / X(3);
    if (!(p_a.z() > options_.min_depth_m && p_a.z() < options_.max_depth_m)) return false;
    bool all_good = true;
    for (size_t j = 0; j < n; ++j) {
      const Eigen::Vector3d pj = views[j].T_ja * p_a;
      const double err_px = pj.z() > 0 ? (pj.head<2>() / pj.z() - views[j].xn).norm() * views[j].fx
                                       : std::numeric_limits<double>::infinity();
      const bool good = err_px <= options_.triangulation_threshold_px;
      if (!good && j == 0) return false;
      if (!good && use[j]) all_good = false;
      use[j] = good;
    }
    if (all_good) break;
    if (pass == 1) return false;
  }
  for (size_t j = 0; j < n; ++j) {
    if (use[j] && (views[j].T_ja * p_a).z() < options_.min_depth_m) return false;
  }
  return true;
}

std::vector<size_t> LongestTrailsFirst::select(const SlidingWindow& /*window*/,
                                               const std::vector<TrailCandidate>& candidates, int max_features) {
  std::vector<size_t> order(candidates.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  // Longest trails first (most constraints), ties in candidate order (camera, id): deterministic.
  std::stable_sort(order.begin(), order.end(), [&candidates](size_t a, size_t b) {
    return candidates[a].observers.size() > candidates[b].observers.size();
  });
  if (static_cast<int>(order.size()) > max_features) order.resize(static_cast<size_t>(max_features));
  return order;
}

void SlidingWindow::setTrailSelector(std::unique_ptr<TrailSelector> selector) {
  selector_ = selector ? std::move(selector) : std::make_unique<LongestTrailsFirst>();
}

Result<std::vector<SlidingWindow::Trail*>> SlidingWindow::selectTrails() {
  std::vector<Trail*> pool;
  for (auto& [key, t] : trails_) {
    if (static_cast<int>(t.observers.size()) < options_.min_feature_keyframes) continue;
    if (!t.has_landmark && !triangulate(t)) continue;
    pool.push_back(&t);
  }
  // The candidates' public description (candidates_ keeps its buffers between optimizations).
  candidates_.resize(pool.size());
  for (size_t i = 0; i < pool.size(); ++i) {
    const Trail& t = *pool[i];
    TrailCandidate& c = candidates_[i];
    c.cam_id = t.cam_id;
    c.feature_id = t.id;
    c.observers.clear();
    for (const Keyframe* kf : t.observers) {
      int k = 0;
      while (keyframes_[static_cast<size_t>(k)].get() != kf) ++k;
      c.observers.push_back(k);
    }
    c.quality = t.quality_count > 0 ? t.quality_sum / t.quality_count : 0.0;
    c.p_w = observationPose(*t.observers.front(), TrailKey(t.cam_id, t.id)) * extrinsic(t.cam_id) * t.anchorPoint();
  }
  const std::vector<size_t> chosen = selector_->select(*this, candidates_, options_.max_features);
  if (static_cast<int>(chosen.size()) > options_.max_features) {
    return Status::Errorf("SlidingWindow: the trail selector chose {} trails (max_features = {})", chosen.size(),
                          options_.max_features);
  }
  std::vector<char> taken(pool.size(), 0);
  std::vector<Trail*> out;
  out.reserve(chosen.size());
  for (const size_t i : chosen) {
    if (i >= pool.size() || taken[i]) {
      return Status::Errorf("SlidingWindow: the trail selector chose candidate {} of {} (out of range or twice)", i,
                            pool.size());
    }
    taken[i] = 1;
    out.push_back(pool[i]);
  }
  return out;
}

Result<WindowSolveSummary> SlidingWindow::optimize() {
  if (keyframes_.size() < 2) return Status::Error("SlidingWindow::optimize: fewer than 2 keyframes");
  auto selected = selectTrails();
  if (!selected.ok()) return selected.status();
  const std::vector<Trail*>& trails = *selected;
  for (auto& [key, t] : trails_) t.in_last_solve = false;
  WindowSolveSummary out;
  out.features_per_camera.assign(cameras_.size(), 0);
  for (const Trail* t : trails) {
    ++out.features_per_camera[static_cast<size_t>(t->cam_id)];
    out.selected.emplace_back(t->cam_id, t->id);
  }
  std::sort(out.selected.begin(), out.selected.end());
  has_latest_cov_ = false;
  const Status solved = options_.solver == WindowSolverType::kCeres ? solveCeres(trails, out) : solveNative(trails, out);
  if (!solved.ok()) return solved;
  if (options_.calibration.estimate_time_offset) {
    for (size_t cam = 0; cam < calib_.size(); ++cam) {
      const double change = calib_[cam].time_offset_s[0] - calib_[cam].prior_mean.time_offset_s;
      if (!(std::abs(change) <= options_.calibration.max_time_offset_change_s)) {
        return Status::Errorf("SlidingWindow: camera {} time offset estimate diverged ({:.1f} ms from its prior, "
                              "more than calibration.max_time_offset_change_s {:.1f} ms)",
                              cam, 1e3 * change, 1e3 * options_.calibration.max_time_offset_change_s);
      }
    }
  }
  // Reprojection RMS [px] without the robust loss; trails whose depth left the valid range lose
  // it; observations far off their trail are removed (the Cauchy loss bounds their influence on
  // this solve, removal keeps them out of triangulation, marginalization and later solves).
  double sq = 0.0;
  int kept_residuals = 0;
  std::vector<TrailKey> rejected_trails;
  for (Trail* t : trails) {
    const double d = 1.0 / t->invDepth();
    if (!(t->invDepth() > 0) || d < options_.min_depth_m || d > options_.max_depth_m) {
      t->has_landmark = false;
      continue;
    }
    const TrailKey key(t->cam_id, t->id);
    const CameraCalibration& cam = cameras_[t->cam_id];
    const Eigen::Matrix2d S = normalizedPlaneSqrtInfo(options_.pixel_noise_px, cam.fx, cam.fy);
    Keyframe* anchor = t->observers.front();
    // With the time offset estimated, every observation is compared at its keyframe's time (E.19).
    const double d_now = calib_[static_cast<size_t>(t->cam_id)].time_offset_s[0];
    auto shifted = [&](const Keyframe& kf) -> Eigen::Vector2d {
      const Eigen::Vector2d& z = kf.obs.at(key);
      if (!options_.calibration.estimate_time_offset) return z;
      const auto v = kf.velocity.find(key);
      return v == kf.velocity.end() ? z : Eigen::Vector2d(z - (d_now - kf.time_offset_s) * v->second);
    };
    const double anchor_err_px =
        (Eigen::Vector2d(t->lm[0], t->lm[1]) - shifted(*anchor)).cwiseProduct(Eigen::Vector2d(cam.fx, cam.fy)).norm();
    if (anchor_err_px > options_.outlier_threshold_px) {
      ++out.num_outliers;
      rejected_trails.push_back(key);  // the anchor observation disagrees with the trail's landmark
      continue;
    }
    t->in_last_solve = true;  // kept (possibly without its outlying observations below)
    std::vector<Keyframe*> bad;
    for (size_t j = 1; j < t->observers.size(); ++j) {
      // [x, y] equals the anchor observation in the inverse-depth model: one factor serves both.
      const Pose T_ic = extrinsic(t->cam_id);
      AnchoredReprojectionFactor g(shifted(*t->observers[j]), T_ic, T_ic, S);
      const double* params[3] = {anchor->pose, t->observers[j]->pose, t->lm};
      // Pose interpolation (App. F): the observations' own poses.
      double pose_a[7], pose_j[7];
      if (anchor->obs_dt.count(key) > 0) params[0] = toPoseArray(observationPose(*anchor, key), pose_a);
      if (t->observers[j]->obs_dt.count(key) > 0)
        params[1] = toPoseArray(observationPose(*t->observers[j], key), pose_j);
      Eigen::Vector2d r;
      g.Evaluate(params, r.data(), nullptr);
      const double err_px = options_.pixel_noise_px * r.norm();
      if (err_px > options_.outlier_threshold_px) {
        bad.push_back(t->observers[j]);
      } else {
        sq += r.squaredNorm();
        ++kept_residuals;
      }
    }
    // Stereo rays (5.1.1): an outlying one leaves alone; it does not count against the trail.
    for (size_t j = 0; j < t->observers.size(); ++j) {
      Keyframe* kf = t->observers[j];
      const auto c = kf->cross.find(key);
      if (c == kf->cross.end()) continue;
      const CameraCalibration& cam2 = cameras_[static_cast<size_t>(c->second.cam)];
      const Eigen::Matrix2d S2 = normalizedPlaneSqrtInfo(options_.pixel_noise_px, cam2.fx, cam2.fy);
      Eigen::Vector2d r;
      if (j == 0) {
        const AnchoredSameFrameFactor g(c->second.xn, extrinsic(t->cam_id), extrinsic(c->second.cam), S2);
        const double* params[1] = {t->lm};
        if (!g.Evaluate(params, r.data(), nullptr)) r.setConstant(std::numeric_limits<double>::infinity());
      } else {
        const AnchoredReprojectionFactor g(c->second.xn, extrinsic(t->cam_id), extrinsic(c->second.cam), S2);
        const double* params[3] = {anchor->pose, kf->pose, t->lm};
        if (!g.Evaluate(params, r.data(), nullptr)) r.setConstant(std::numeric_limits<double>::infinity());
      }
      if (options_.pixel_noise_px * r.norm() > options_.outlier_threshold_px) {
        kf->cross.erase(c);
      } else {
        sq += r.squaredNorm();
        ++kept_residuals;
      }
    }
    if (bad.empty()) continue;
    ++out.num_outliers;
    if (2 * bad.size() >= t->observers.size() - 1) {
      rejected_trails.push_back(key);  // most observations disagree with the anchor: the anchor is suspect
      continue;
    }
    for (Keyframe* kf : bad) {
      kf->erase(key);
      t->observers.erase(std::find(t->observers.begin(), t->observers.end(), kf));
    }
  }
  for (const TrailKey& key : rejected_trails) {
    for (Keyframe* kf : trails_.at(key).observers) kf->erase(key);
    trails_.erase(key);
  }
  out.reprojection_rms_px =
      kept_residuals > 0 ? options_.pixel_noise_px * std::sqrt(sq / (2.0 * kept_residuals)) : 0.0;

  return out;
}

Result<Eigen::MatrixXd> SlidingWindow::latestCovariance() const {
  if (!has_latest_cov_)
    return Status::Error("SlidingWindow: no covariance (not optimized, or singular Hessian)");
  return last_hessian_latest_cov_;
}

double SlidingWindow::parallaxPx(const Keyframe& a, const Keyframe& b) const {
  // Mean translation-induced parallax between a and b [px]: each observation in a is rotated into
  // b's camera with the estimated relative rotation R_{c_b c_a} = R_bcᵀ R_wbᵀ(b) R_wb(a) R_bc
  // before it is compared with its observation in b, so that a rotation in place (a yaw in hover)
  // does not count as parallax (3.6.3: "poses separated by a sufficient translation").
  double sum = 0.0;
  int n = 0;
  // With several cameras only the master camera's observations count (5.3.5).
  const auto counted = [&](const TrailKey& key) { return parallax_camera_ < 0 || key.first == parallax_camera_; };
  if (!options_.parallax_without_rotation) {  // the raw pixel parallax (rotation included)
    for (const auto& [key, xa] : a.obs) {
      if (!counted(key)) continue;
      auto it = b.obs.find(key);
      if (it == b.obs.end()) continue;
      sum += (xa - it->second).norm() * cameras_[key.first].fx;
      ++n;
    }
    return n > 0 ? sum / n : 0.0;
  }
  const Eigen::Matrix3d R_ba = b.T_wb().R().transpose() * a.T_wb().R();  // R_{b_b b_a}
  int last_cam = -1;
  Eigen::Matrix3d R_cc;
  for (const auto& [key, xa] : a.obs) {
    if (!counted(key)) continue;
    auto it = b.obs.find(key);
    if (it == b.obs.end()) continue;
    const CameraCalibration& cam = cameras_[key.first];
    if (key.first != last_cam) {
      const Eigen::Matrix3d R_ic = extrinsic(key.first).R();
      R_cc = R_ic.transpose() * R_ba * R_ic;
      last_cam = key.first;
    }
    const Eigen::Vector3d f = R_cc * Eigen::Vector3d(xa.x(), xa.y(), 1.0);
    if (!(f.z() > 0.0)) continue;  // behind b's camera after the rotation: no usable comparison
    sum += (f.head<2>() / f.z() - it->second).norm() * cam.fx;
    ++n;
  }
  return n > 0 ? sum / n : 0.0;
}

void SlidingWindow::reanchor(Trail& trail, const Keyframe* leaving) {
  const TrailKey key(trail.cam_id, trail.id);
  const bool was_anchor = !trail.observers.empty() && trail.observers.front() == leaving;
  std::optional<Eigen::Vector3d> p_w;
  if (was_anchor && trail.has_landmark)
    p_w = observationPose(*leaving, key) * extrinsic(trail.cam_id) * trail.anchorPoint();
  trail.observers.erase(std::remove(trail.observers.begin(), trail.observers.end(), leaving),
                        trail.observers.end());
  if (!was_anchor || trail.observers.empty()) return;
  trail.has_landmark = false;
  if (p_w) {
    const Pose T_cw = (observationPose(*trail.observers.front(), key) * extrinsic(trail.cam_id)).inverse();
    const Eigen::Vector3d p_ci = T_cw * *p_w;
    if (p_ci.z() > options_.min_depth_m && p_ci.z() < options_.max_depth_m) setLandmark(trail, p_ci);
  }
}

Result<bool> SlidingWindow::marginalize() {
  if (static_cast<int>(keyframes_.size()) <= options_.window_size) return false;
  const size_t n = keyframes_.size();
  const Keyframe& second = *keyframes_[n - 2];
  const Keyframe& newest = *keyframes_[n - 1];
  bool oldest = parallaxPx(second, newest) >= options_.keyframe_parallax_px;
  if (!oldest && options_.parallax_without_rotation) {
    // Without translation, dropping the second newest is only safe while the newest keyframe stays
    // tied to the older ones visually: in a fast turn most of its features were first seen in the
    // second newest, and dropping that keyframe would leave the newest state almost unconstrained
    // by vision (measured on the room flight: a 0.17 m transient during a turn). Keep it, and
    // marginalize the oldest, when fewer than kMinTiedFraction of the newest keyframe's trails are
    // also observed by a keyframe older than the second newest.
    constexpr double kMinTiedFraction = 0.5;
    int tied = 0, counted = 0;
    for (const auto& [key, xn] : newest.obs) {
      if (parallax_camera_ >= 0 && key.first != parallax_camera_) continue;  // master only (5.3.5)
      ++counted;
      const auto it = trails_.find(key);
      if (it != trails_.end() && it->second.observers.size() >= 2 && it->second.observers.front() != &second) ++tied;
    }
    oldest = tied < kMinTiedFraction * static_cast<double>(counted);
  }
  if (!oldest && second.imu_from_prev && newest.imu_from_prev) {
    // Dropping the second newest merges the preintegrations on either side of it. In a long hover
    // that merged span would grow until the newest IMU factor exceeds max_imu_factor_dt_s and is
    // left out of the problem (3.169 with the thesis' long-interval rule), leaving the newest state
    // without inertial constraints. Keep the second newest instead (marginalize the oldest), which
    // caps every IMU factor's span at max_imu_factor_dt_s.
    const double merged_s = second.imu_from_prev->deltaT() + newest.imu_from_prev->deltaT();
    oldest = merged_s > options_.max_imu_factor_dt_s;
  }
  // The gauge keyframe (the initial window's newest, GaugePriorOptions::keyframe) leaves the window
  // only after the first marginalization has carried its gauge prior into the prior: dropping it
  // would discard the prior, and moving the gauge to the next keyframe forgets the uncertainty
  // between the two (measured on the hybrid flight at rest: yaw NEES 3.7 / 1 with such moves).
  if (!oldest && priors_.empty() && gauge_kf_ == &second && options_.use_marginalization) oldest = true;
  const Status s = oldest ? marginalizeOldest() : dropSecondNewest();
  if (!s.ok()) return s;
  return oldest;
}

std::set<std::pair<int, int64_t>> SlidingWindow::trailsKeptOutOfThePrior(const Keyframe& k0) const {
  // A trail anchored in the leaving keyframe normally takes all its observations into the prior
  // (3.6.4), so the window loses it. Right after an initialization nearly every trail is anchored
  // in the first keyframe: marginalizing it would leave the window without a single trail
  // (measured on the rendered real-IMU flight: 148 trails -> 0, a reset 0.2 s after the first
  // initialization). So the window keeps at least min_trails_after_marginalization trails: if
  // fewer would remain, the longest trails still tracked in the newest keyframe instead drop their
  // anchor observation (discarded, not double counted) and continue from the next keyframe.
  using Key = std::pair<int, int64_t>;
  std::set<Key> keep;
  const int wanted = options_.min_trails_after_marginalization;
  if (wanted <= 0 || keyframes_.size() < 2) return keep;
  const Keyframe* newest = keyframes_.back().get();
  int remaining = 0;
  std::vector<std::pair<int, Key>> candidates;  // (observers without k0, key)
  for (const auto& [key, t] : trails_) {
    const bool anchored_here = !t.observers.empty() && t.observers.front() == &k0;
    const int others = static_cast<int>(t.observers.size()) - (k0.obs.count(key) > 0 ? 1 : 0);
    if (!anchored_here || !t.has_landmark || t.observers.size() < 2) {
      if (others >= options_.min_feature_keyframes) ++remaining;
      continue;
    }
    if (others >= options_.min_feature_keyframes && newest->obs.count(key) > 0) candidates.emplace_back(others, key);
  }
  if (remaining >= wanted) return keep;
  // Longest first, ties in key order (trails_ is ordered): deterministic.
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  for (const auto& [n, key] : candidates) {
    if (remaining >= wanted) break;
    keep.insert(key);
    ++remaining;
  }
  return keep;
}

Status SlidingWindow::marginalizeOldest() {
  Keyframe* k0 = keyframes_.front().get();
  std::vector<TrailKey> marginalized_trails;
  if (options_.use_marginalization) {
    // The trails whose landmark and observations enter the prior: anchored in k0, with a landmark,
    // not kept in the window (trailsKeptOutOfThePrior) and, with marginalize_only_solved_trails,
    // optimized and outlier-checked by the last solve. A trail beyond max_features (or one that
    // lost its landmark) has a triangulated, never-optimized landmark and unchecked observations,
    // which the prior would then hold as exact information; its anchor observation leaves with k0
    // and the trail continues, re-anchored (reanchor below).
    const std::set<std::pair<int, int64_t>> continuing = trailsKeptOutOfThePrior(*k0);
    std::vector<Trail*> into_prior;
    for (auto& [key, t] : trails_) {
      if (continuing.count(key) > 0) continue;  // loses its anchor observation, re-anchored below
      if (t.observers.size() < 2 || t.observers.front() != k0 || !t.has_landmark ||
          (options_.marginalize_only_solved_trails && !t.in_last_solve))
        continue;
      into_prior.push_back(&t);
      marginalized_trails.push_back(key);
    }
    Problem p;
    if (Status s = describeMarginalization(p, into_prior); !s.ok()) return s;
    MarginalizationBuilder builder;
    if (Status s = toMarginalizationBuilder(p, builder); !s.ok()) return s;
    std::vector<const double*> marginalized = {k0->pose, k0->sb};
    for (const int b : p.landmark_block) marginalized.push_back(p.blocks[static_cast<size_t>(b)].info.address);
    auto prior = builder.marginalize(marginalized, options_.marginalization);
    if (!prior.ok()) return prior.status();
    std::vector<std::shared_ptr<const MarginalizationPrior>> kept;
    for (const auto& old : priors_) {
      bool touches = false;
      for (const auto& b : old->blocks) touches = touches || b.address == k0->pose || b.address == k0->sb;
      if (!touches) kept.push_back(old);  // shares no block with k0: carried over unchanged
    }
    kept.push_back(std::make_shared<const MarginalizationPrior>(std::move(*prior)));
    priors_ = std::move(kept);
  }
  if (!options_.reuse_marginalized_observations) {
    // Every observation of these trails is now inside the prior: using any of them again would
    // count it twice. The feature may continue as a new trail from the next keyframe on.
    for (const TrailKey& key : marginalized_trails) {
      for (Keyframe* kf : trails_.at(key).observers) kf->erase(key);
      trails_.erase(key);
    }
  }
  for (auto it = trails_.begin(); it != trails_.end();) {
    reanchor(it->second, k0);
    it = it->second.observers.empty() ? trails_.erase(it) : std::next(it);
  }
  const bool gauge_leaves = gauge_kf_ == k0;
  keyframes_.pop_front();
  keyframes_.front()->imu_from_prev.reset();
  if (!priors_.empty()) {
    gauge_kf_ = nullptr;  // the prior holds the gauge now
  } else if (gauge_leaves) {
    gauge_kf_ = keyframes_.front().get();  // no marginalization: the gauge moves on (refreshed at its value)
  }
  return Status::Ok();
}

Status SlidingWindow::dropSecondNewest() {
  const size_t n = keyframes_.size();
  Keyframe* drop = keyframes_[n - 2].get();
  Keyframe* newest = keyframes_[n - 1].get();
  // Marginalize the dropped keyframe's blocks out of any prior that holds them.
  for (auto& prior : priors_) {
    bool touches = false;
    for (const auto& b : prior->blocks) touches = touches || b.address == drop->pose || b.address == drop->sb;
    if (!touches) continue;
    MarginalizationBuilder builder;
    std::vector<const double*> marginalized;
    for (const auto& b : prior->blocks) {
      builder.addParameterBlock(b);
      if (b.address == drop->pose || b.address == drop->sb) marginalized.push_back(b.address);
    }
    if (Status s = builder.addPrior(*prior); !s.ok()) return s;
    auto reduced = builder.marginalize(marginalized, options_.marginalization);
    if (!reduced.ok()) return reduced.status();
    prior = std::make_shared<const MarginalizationPrior>(std::move(*reduced));
  }
  // Merge the preintegrations on either side of the dropped keyframe (same raw samples).
  if (drop->imu_from_prev && newest->imu_from_prev) {
    const Preintegrator& a = *drop->imu_from_prev;
    ImuOptions at = imu_options_;  // at the first part's linearization point (biases, intrinsics)
    at.L_a = a.linearizationAccIntrinsics();
    at.L_w = a.linearizationGyroIntrinsics();
    Preintegrator merged(at, a.linearizationAccBias(), a.linearizationGyroBias());
    merged.start(a.samples().front());
    for (size_t i = 1; i < a.samples().size(); ++i) {
      if (Status s = merged.addSample(a.samples()[i]); !s.ok()) return s;
    }
    for (const ImuSample& s : newest->imu_from_prev->samples()) {
      if (Status st = merged.addSample(s); !st.ok()) return st;
    }
    newest->imu_from_prev = std::move(merged);
  } else {
    newest->imu_from_prev.reset();
  }
  for (auto it = trails_.begin(); it != trails_.end();) {
    reanchor(it->second, drop);
    it = it->second.observers.empty() ? trails_.erase(it) : std::next(it);
  }
  const bool gauge_leaves = gauge_kf_ == drop;
  keyframes_.erase(keyframes_.begin() + static_cast<long>(n - 2));
  // Before the first marginalization the gauge prior is a factor of the window, not yet part of a
  // prior: when its keyframe (the initial window's newest) is dropped, it moves to the newest
  // keyframe, at that keyframe's current value (the same frame; refreshed at the next solve).
  if (gauge_leaves) gauge_kf_ = newest;
  return Status::Ok();
}

size_t SlidingWindow::indexOf(const Keyframe* kf) const {
  size_t i = 0;
  while (i < keyframes_.size() && keyframes_[i].get() != kf) ++i;
  return i;
}

std::optional<PoseInterpolation> SlidingWindow::observationBracket(const Keyframe& kf, const TrailKey& key) const {
  if (options_.observation_pose_from_imu) return std::nullopt;  // a fixed offset of the keyframe pose instead
  const auto it = kf.obs_dt.find(key);
  if (it == kf.obs_dt.end()) return std::nullopt;
  return bracketAt(kf.t_ns + static_cast<Timestamp>(std::llround(it->second * 1e9)));
}

std::optional<PoseInterpolation> SlidingWindow::bracketAt(Timestamp t) const {
  if (keyframes_.size() < 2) return std::nullopt;
  // (F.3)-(F.4) over the window's keyframes: a = the last keyframe before t, b = the first after;
  // before the first keyframe or after the last the two nearest (extrapolation, F.2).
  const size_t n = keyframes_.size();
  size_t b = 1;
  while (b + 1 < n && keyframes_[b]->t_ns < t) ++b;
  const size_t a = b - 1;
  const double span = toSec(keyframes_[b]->t_ns - keyframes_[a]->t_ns);
  return PoseInterpolation{static_cast<int>(a), static_cast<int>(b), toSec(t - keyframes_[a]->t_ns) / span};  // (F.5)
}

Pose SlidingWindow::observationPose(const Keyframe& kf, const TrailKey& key) const {
  if (options_.observation_pose_from_imu) return kf.T_wb() * observationOffset(kf, key);
  const std::optional<PoseInterpolation> br = observationBracket(kf, key);
  if (!br) return kf.T_wb();
  return interpolatePose(keyframes_[static_cast<size_t>(br->a)]->pose, keyframes_[static_cast<size_t>(br->b)]->pose,
                         br->lambda);
}

Pose SlidingWindow::observationOffset(const Keyframe& kf, const TrailKey& key) const {
  const auto it = kf.obs_dt.find(key);
  if (it == kf.obs_dt.end()) return Pose();
  // The offset depends on kf's state and on the pose of the keyframe at the gap's other side.
  const size_t k = indexOf(&kf);
  const Keyframe* other = it->second > 0.0 ? (k + 1 < keyframes_.size() ? keyframes_[k + 1].get() : nullptr)
                                            : (k > 0 ? keyframes_[k - 1].get() : nullptr);
  std::array<double, Keyframe::kOffsetStateSize> state{};
  std::copy(kf.pose, kf.pose + 7, state.begin());
  std::copy(kf.sb, kf.sb + 9, state.begin() + 7);
  if (other != nullptr) std::copy(other->pose, other->pose + 7, state.begin() + 16);
  for (const Keyframe::ImuOffset& c : kf.imu_offsets)
    if (c.dt_s == it->second && c.state == state) return c.T_bt;
  // A few distinct times per keyframe (one per secondary frame); entries of old states go.
  kf.imu_offsets.erase(std::remove_if(kf.imu_offsets.begin(), kf.imu_offsets.end(),
                                      [&](const Keyframe::ImuOffset& c) { return c.state != state; }),
                       kf.imu_offsets.end());
  kf.imu_offsets.push_back({it->second, state, offsetAt(kf, it->second)});
  return kf.imu_offsets.back().T_bt;
}

Pose SlidingWindow::offsetAt(const Keyframe& kf, double dt_s) const {
  // The observation's time t lies between kf and its neighbour on that side: keyframes a (earlier)
  // and b (later), span T, with the preintegration of b (its IMU samples over [t_a, t_b]).
  // With the deltas α, γ over [t_a, t] (3.31-3.33, at a's bias estimate) and α_T over the span,
  //   R_t = R_a γ(τ),   p_t = p_a + (τ/T)(p_b − p_a − ½ g T² − R_a α_T) + ½ g τ² + R_a α(τ),
  // τ = t − t_a: the IMU's motion profile between the two keyframe poses, the velocity at a being
  // the one they imply (p_b = p_a + v_a T + ½ g T² + R_a α_T) — so no velocity estimate enters,
  // only poses that vision constrains directly (an estimated v_a right after the initialization can
  // be off by enough to move a 33 ms-away observation by pixels).
  const size_t k = indexOf(&kf);
  const Timestamp t = kf.t_ns + static_cast<Timestamp>(std::llround(dt_s * 1e9));
  const Keyframe* a = nullptr;
  const Keyframe* b = nullptr;
  if (dt_s > 0.0 && k + 1 < keyframes_.size()) {
    a = &kf;
    b = keyframes_[k + 1].get();
  } else if (dt_s < 0.0 && k > 0) {
    a = keyframes_[k - 1].get();
    b = &kf;
  }
  if (a != nullptr && b->imu_from_prev && b->imu_from_prev->startTime() <= a->t_ns &&
      b->imu_from_prev->endTime() >= b->t_ns && a->t_ns < t && t < b->t_ns) {
    const Preintegrator& pre = *b->imu_from_prev;
    const Eigen::Vector3d b_a(a->sb[3], a->sb[4], a->sb[5]), b_w(a->sb[6], a->sb[7], a->sb[8]);
    const Result<Preintegrator> part = Preintegrator::fromBuffer(pre.options(), pre.samples(), a->t_ns, t, b_a, b_w);
    if (part.ok()) {
      const ImuDelta& d = part->delta();
      const ImuDelta whole = pre.corrected(b_a, b_w);
      const Pose T_wa = a->T_wb(), T_wb = b->T_wb();
      const Eigen::Vector3d g = imu_options_.gravity();
      const double tau = toSec(t - a->t_ns), span = toSec(b->t_ns - a->t_ns);
      const Eigen::Vector3d p_t = T_wa.p + (tau / span) * (T_wb.p - T_wa.p - 0.5 * g * span * span - T_wa.q * whole.alpha) +
                                  0.5 * g * tau * tau + T_wa.q * d.alpha;
      const Pose T_wt((T_wa.q * d.gamma).normalized(), p_t);
      return kf.T_wb().inverse() * T_wt;
    }
  }
  // No samples across the gap (the newest keyframe's future, the oldest one's past): the App. F
  // pose interpolation (extrapolation) of the window, relative to kf.
  const std::optional<PoseInterpolation> br = bracketAt(t);
  if (!br) return Pose();
  return kf.T_wb().inverse() * interpolatePose(keyframes_[static_cast<size_t>(br->a)]->pose,
                                               keyframes_[static_cast<size_t>(br->b)]->pose, br->lambda);
}

}  // namespace msvio
