// Pseudo-keyframes of the secondary cameras at the master keyframes (frontend/pseudo_keyframes.h;
// thesis 5.1-5.3, Fig. 5.6).
#include "msvio/frontend/pseudo_keyframes.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "msvio/frontend/trail_interpolation.h"

namespace msvio {
namespace {

Timestamp toNs(double s) { return static_cast<Timestamp>(std::llround(s * 1e9)); }

/// The observation of track `id` in `f` (features sorted by id), or null.
const FeatureObservation* findTrack(const FeatureFrame& f, int64_t id) {
  auto it = std::lower_bound(f.features.begin(), f.features.end(), id,
                             [](const FeatureObservation& o, int64_t x) { return o.id < x; });
  return it != f.features.end() && it->id == id ? &*it : nullptr;
}

// Frames kept per camera beyond what a waiting keyframe needs: the stream is ordered by IMU-clock
// time, so a keyframe arriving later is at or after every frame before it; quadratic interpolation
// needs the two frames at or before it (τ_{j−1}, τ_j).
constexpr size_t kKeepFrames = 4;
// Keyframes waiting for their bracketing frames at most (a camera silent for longer gives up).
constexpr size_t kMaxWaiting = 16;

}  // namespace

PseudoKeyframeAssembler::PseudoKeyframeAssembler(const MultiCameraOptions& options,
                                                 std::vector<int> secondary)
    : options_(options) {
  for (const int c : secondary) cams_.push_back({c, {}});
}

void PseudoKeyframeAssembler::addFrame(const FeatureFrame& frame) {
  for (Camera& c : cams_) {
    if (c.cam_id != frame.cam_id) continue;
    if (!c.frames.empty() && frame.t_ns <= c.frames.back().t_ns) return;  // out of order: never used
    c.frames.push_back(frame);
    update();
    trim();
    return;
  }
}

void PseudoKeyframeAssembler::addKeyframe(Timestamp t_ns, int clock_cam) {
  if (cams_.empty()) return;
  waiting_.push_back({t_ns, std::vector<char>(cams_.size(), 0)});
  for (size_t i = 0; i < cams_.size(); ++i) {
    if (cams_[i].cam_id == clock_cam) waiting_.back().settled[i] = 1;  // its keyframe is the real one
  }
  while (waiting_.size() > kMaxWaiting) waiting_.pop_front();
  update();
  trim();
}

bool PseudoKeyframeAssembler::awaits(Timestamp t_ns, int clock_cam) const {
  if (options_.mode != MultiCameraMode::kSynchronized) return false;
  const Timestamp tol = toNs(options_.sync_tolerance_s);
  for (const Camera& c : cams_) {
    if (c.cam_id == clock_cam) continue;
    if (c.frames.empty() || c.frames.back().t_ns < t_ns - tol) return true;
  }
  return false;
}

std::vector<FeatureFrame> PseudoKeyframeAssembler::takeReady() {
  std::stable_sort(ready_.begin(), ready_.end(), [](const FeatureFrame& a, const FeatureFrame& b) {
    return a.t_ns != b.t_ns ? a.t_ns < b.t_ns : a.cam_id < b.cam_id;
  });
  std::vector<FeatureFrame> out = std::move(ready_);
  ready_.clear();
  return out;
}

void PseudoKeyframeAssembler::clearKeyframes() {
  waiting_.clear();
  ready_.clear();
}

PseudoKeyframeAssembler::Outcome PseudoKeyframeAssembler::make(const MultiCameraOptions& options,
                                                               const std::deque<FeatureFrame>& frames,
                                                               Timestamp t, FeatureFrame& out,
                                                               const CameraRotation* rotation,
                                                               bool* not_derotated) {
  if (not_derotated) *not_derotated = false;
  out = FeatureFrame();
  out.t_ns = t;
  if (frames.empty()) return Outcome::kWait;
  out.cam_id = frames.back().cam_id;
  if (options.mode == MultiCameraMode::kSynchronized) {
    // 5.1.1: the frame of the same instant, as it is.
    const Timestamp tol = toNs(options.sync_tolerance_s);
    for (const FeatureFrame& f : frames) {
      if (std::llabs(f.t_ns - t) <= tol) {
        out.features = f.features;
        return Outcome::kMade;
      }
    }
    return frames.back().t_ns > t + tol ? Outcome::kNone : Outcome::kWait;
  }
  // 5.2: j = the last frame at or before t; τ_{j+1} must have arrived (no extrapolation).
  auto after = std::upper_bound(frames.begin(), frames.end(), t,
                                [](Timestamp x, const FeatureFrame& f) { return x < f.t_ns; });
  if (after == frames.begin()) return Outcome::kNone;  // t precedes every buffered frame
  const size_t j = static_cast<size_t>(after - frames.begin()) - 1;
  const FeatureFrame& a = frames[j];
  if (a.t_ns == t) {  // a frame at the keyframe's instant: its observations are exact
    out.features = a.features;
    return Outcome::kMade;
  }
  if (after == frames.end()) return Outcome::kWait;
  const FeatureFrame& b = *after;
  const Timestamp max_gap = toNs(options.max_frame_gap_s);
  if (b.t_ns - a.t_ns > max_gap) return Outcome::kNone;  // frames lost or dark in between
  if (options.interpolation == TrailInterpolation::kPose || options.interpolation == TrailInterpolation::kImu) {
    // App. F: the nearer frame's observations at their own time; the window interpolates the pose
    // (pose) or propagates the keyframe's state with the IMU to that time (imu).
    const FeatureFrame& nearer = t - a.t_ns <= b.t_ns - t ? a : b;
    out.features = nearer.features;
    out.observed_ns = nearer.t_ns;
    return Outcome::kMade;
  }
  // τ_{j−1} for (5.5) — and, for the error estimate of multicamera.interpolation_noise, for the
  // linear interpolant's next order; τ_{j−2} for the quadratic's (a cubic through four frames).
  const bool quadratic = options.interpolation == TrailInterpolation::kQuadratic;
  const bool noise = options.interpolation_noise;
  const FeatureFrame* p = nullptr;
  if ((quadratic || noise) && j > 0 && a.t_ns - frames[j - 1].t_ns <= max_gap) p = &frames[j - 1];
  const FeatureFrame* pp = nullptr;
  if (quadratic && noise && p != nullptr && j > 1 && p->t_ns - frames[j - 2].t_ns <= max_gap) pp = &frames[j - 2];
  const Eigen::Vector2d w2 = linearTrailWeights(t, a.t_ns, b.t_ns);
  const Eigen::Vector3d w3 = p ? quadraticTrailWeights(t, p->t_ns, a.t_ns, b.t_ns) : Eigen::Vector3d::Zero();
  const Eigen::Vector4d w4 =
      pp ? cubicTrailWeights(t, pp->t_ns, p->t_ns, a.t_ns, b.t_ns) : Eigen::Vector4d::Zero();
  const double dt_ab = toSec(b.t_ns - a.t_ns);
  // derotate: each frame's rotation to the camera at t; all or none (a missing one: plain).
  std::array<Eigen::Matrix3d, 4> R;  // frames b, a, p, pp
  bool derotate = options.derotate && rotation != nullptr && *rotation;
  const FeatureFrame* used[4] = {&b, &a, p, pp};
  for (size_t i = 0; i < 4 && derotate; ++i) {
    if (used[i] == nullptr) continue;
    const std::optional<Eigen::Quaterniond> q = (*rotation)(b.cam_id, used[i]->t_ns, t);
    if (!q) derotate = false;
    if (q) R[i] = q->toRotationMatrix();
  }
  if (not_derotated && options.derotate && rotation != nullptr && *rotation && !derotate) *not_derotated = true;
  // A point of frame i on the normalized plane of the camera at t (its bearing rotated); false
  // when the rotated bearing leaves the front half-space (not interpolable there).
  auto at_t = [&](size_t i, const Eigen::Vector2d& xn, Eigen::Vector2d* x) {
    if (!derotate) {
      *x = xn;
      return true;
    }
    const Eigen::Vector3d f = R[i] * Eigen::Vector3d(xn.x(), xn.y(), 1.0);
    if (f.z() < 0.1 * f.norm()) return false;
    *x = f.head<2>() / f.z();
    return true;
  };
  out.features.reserve(b.features.size());
  for (const FeatureObservation& ob : b.features) {
    const FeatureObservation* oa = findTrack(a, ob.id);
    if (!oa) continue;  // not tracked across the bracket: no interpolant
    const FeatureObservation* op = p ? findTrack(*p, ob.id) : nullptr;
    const FeatureObservation* opp = pp && op ? findTrack(*pp, ob.id) : nullptr;
    Eigen::Vector2d xb, xa, xp = Eigen::Vector2d::Zero(), xpp = Eigen::Vector2d::Zero();
    if (!at_t(0, ob.xn, &xb) || !at_t(1, oa->xn, &xa)) continue;
    if (op && !at_t(2, op->xn, &xp)) op = nullptr;
    if (opp && !at_t(3, opp->xn, &xpp)) opp = nullptr;
    FeatureObservation o = ob;
    const Eigen::Vector2d lin = w2[0] * xa + w2[1] * xb;
    if (op && quadratic) {
      o.xn = w3[0] * xp + w3[1] * xa + w3[2] * xb;  // (5.5)
      o.px = w3[0] * op->px + w3[1] * oa->px + w3[2] * ob.px;
      if (opp)  // the quadratic interpolant's error: its distance to the cubic through τ_{j−2}
        o.interpolation_error_xn = (w4[0] * xpp + w4[1] * xp + w4[2] * xa + w4[3] * xb - o.xn).norm();
    } else {
      o.xn = lin;  // (5.4); also a track new in τ_j under quadratic
      o.px = w2[0] * oa->px + w2[1] * ob.px;
      if (op && noise)  // the linear interpolant's error: its distance to the quadratic (5.5)
        o.interpolation_error_xn = (w3[0] * xp + w3[1] * xa + w3[2] * xb - lin).norm();
    }
    o.velocity = (ob.xn - oa->xn) / dt_ab;
    o.age = oa->age;  // frames observed up to τ_j
    out.features.push_back(o);
  }
  return Outcome::kMade;
}

void PseudoKeyframeAssembler::update() {
  for (Waiting& w : waiting_) {
    for (size_t i = 0; i < cams_.size(); ++i) {
      if (w.settled[i]) continue;
      FeatureFrame f;
      bool plain = false;
      const Outcome o = make(options_, cams_[i].frames, w.t_ns, f, &rotation_, &plain);
      if (o == Outcome::kWait) continue;
      if (plain) ++not_derotated_;
      w.settled[i] = 1;
      if (o == Outcome::kMade) {
        f.cam_id = cams_[i].cam_id;
        ready_.push_back(std::move(f));
      }
    }
  }
  waiting_.erase(std::remove_if(waiting_.begin(), waiting_.end(),
                                [](const Waiting& w) {
                                  return std::all_of(w.settled.begin(), w.settled.end(),
                                                     [](char s) { return s != 0; });
                                }),
                 waiting_.end());
}

void PseudoKeyframeAssembler::trim() {
  for (size_t i = 0; i < cams_.size(); ++i) {
    std::deque<FeatureFrame>& frames = cams_[i].frames;
    // The oldest keyframe this camera still owes: keep from the frame before its τ_j.
    size_t keep_from = frames.size() > kKeepFrames ? frames.size() - kKeepFrames : 0;
    for (const Waiting& w : waiting_) {
      if (w.settled[i]) continue;
      auto after = std::upper_bound(frames.begin(), frames.end(), w.t_ns,
                                    [](Timestamp x, const FeatureFrame& f) { return x < f.t_ns; });
      const size_t j = static_cast<size_t>(after - frames.begin());
      keep_from = std::min(keep_from, j >= 2 ? j - 2 : 0);
      break;  // waiting_ is in keyframe order: the first unsettled one is the oldest
    }
    frames.erase(frames.begin(), frames.begin() + static_cast<long>(keep_from));
  }
}

}  // namespace msvio
