#pragma once
/// @file Secondary cameras' observations at the master camera's keyframes (thesis 5.1, 5.2, 5.3.1,
/// Fig. 5.6): the assembly step between the per-camera front-ends and the back-end.
///
/// The master camera's keyframes drive the window; a secondary camera contributes, per master
/// keyframe at (compensated, IMU-clock) time t_k, one **pseudo-keyframe**: its features' observations
/// at t_k, with its cam_id —
///  - synchronized cameras (5.1.1): the secondary frame stamped t_k (within sync_tolerance_s),
///    taken as it is;
///  - asynchronous cameras (5.1.2, 5.2): interpolated on the image plane from the secondary
///    frames whose stamps bracket t_k, τ_j ≤ t_k < τ_{j+1} — linear (5.4) from those two, or
///    quadratic (5.5) from τ_{j−1}, τ_j, τ_{j+1}; a feature not tracked in τ_{j−1} (new in τ_j) is
///    interpolated linearly. Nothing is extrapolated: a pseudo-keyframe is made once its
///    bracketing frame τ_{j+1} has arrived, and none when the bracket spans more than
///    max_frame_gap_s (dropped or dark frames) or t_k precedes the buffered frames;
///  - pose interpolation (App. F): of the same bracket the frame nearer t_k, as it is, with its own
///    stamp (FeatureFrame::observed_ns); the window takes it at the pose interpolated there.
/// Pseudo-keyframes are handed over as they complete (takeReady); the back-end uses those that
/// arrived before its latest master keyframe (5.3.2), so the secondary camera never delays an
/// optimization (asynchronous); synchronized frames of t_k normally follow the master frame at
/// once in the stream, and the back-end may hold the keyframe for them (awaits()).
/// Deterministic: stream order only.

#include <array>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <vector>

#include <Eigen/Geometry>

#include "msvio/core/params.h"
#include "msvio/core/status.h"
#include "msvio/core/time.h"
#include "msvio/frontend/feature_frame.h"
#include "msvio/frontend/stereo_options.h"

namespace msvio {

/// How the secondary cameras' observations enter the window (thesis Ch. 5).
enum class MultiCameraMode {
  kOff,           ///< the master camera only (secondary images are ignored)
  kSynchronized,  ///< same-stamp secondary frames at each master keyframe (5.1.1)
  kAsynchronous,  ///< image-plane trail interpolation at each master keyframe (5.1.2, 5.2)
};
constexpr std::array<EnumName<MultiCameraMode>, 3> enumNames(MultiCameraMode) {
  return {{{MultiCameraMode::kOff, "off"},
           {MultiCameraMode::kSynchronized, "synchronized"},
           {MultiCameraMode::kAsynchronous, "asynchronous"}}};
}

/// How an asynchronous secondary camera's observation meets a master keyframe (5.1.2, 5.2.1).
enum class TrailInterpolation {
  kLinear,     ///< image-plane trail interpolation (5.4), two frames
  kQuadratic,  ///< image-plane trail interpolation (5.5), three frames
  /// Pose interpolation (App. F, the baseline of 5.1.2): the bracketing frame nearer the keyframe,
  /// as observed at its own time; the window interpolates the pose there (needs window.solver: ceres)
  kPose,
  /// Not in the thesis: the bracketing frame nearer the keyframe, as observed at its own time; the
  /// window takes that time's pose from the keyframe's state propagated with the IMU samples across
  /// the gap (SlidingWindow::observationOffset) — no image-plane or constant-velocity assumption.
  kImu,
};
constexpr std::array<EnumName<TrailInterpolation>, 4> enumNames(TrailInterpolation) {
  return {{{TrailInterpolation::kLinear, "linear"},
           {TrailInterpolation::kQuadratic, "quadratic"},
           {TrailInterpolation::kPose, "pose"},
           {TrailInterpolation::kImu, "imu"}}};
}

/// Config section `estimator.multicamera`.
struct MultiCameraOptions {
  MultiCameraMode mode = MultiCameraMode::kOff;
  TrailInterpolation interpolation = TrailInterpolation::kLinear;
  /// Synchronized: a secondary frame belongs to a master keyframe when their compensated stamps
  /// differ by at most this [s].
  double sync_tolerance_s = 0.001;
  /// Asynchronous: the frames a pseudo-keyframe is interpolated from may be at most this far
  /// apart (successive frames; more means frames were lost) [s].
  double max_frame_gap_s = 0.15;
  /// Not in the thesis: weight each interpolated pseudo-observation by its estimated
  /// interpolation error — the distance of the interpolant to the next higher-order one through
  /// one more frame (linear: the quadratic of 5.5; quadratic: a cubic) — added in quadrature to the
  /// pixel noise, so that fast, accelerating image motion is not trusted like a measurement.
  bool interpolation_noise = false;
  /// Not in the thesis: linear / quadratic interpolation of the trails after rotating every
  /// bracketing frame's observations to the camera orientation at the keyframe's time with the
  /// gyro (PseudoKeyframeAssembler::CameraRotation), so that only the translational image motion
  /// is interpolated — the rotation, the fast and non-polynomial part in a sharp stop or turn, is
  /// then exact up to the gyro's error. On by default: measured better or equal on every
  /// asynchronous flight (docs/multicamera.md, "Derotated trail interpolation").
  bool derotate = true;
  /// Beyond the thesis (issue 13): when the camera that clocks the keyframes has tracked fewer
  /// than failure.min_tracked_features for handover_frames of its frames (dark, covered, a blank
  /// wall) while another camera tracks enough, that camera takes the keyframe clock over without a
  /// reset; the configured master takes it back after handback_frames good frames of its own.
  bool handover = false;
  int handover_frames = 3;   ///< [-] poor frames of the clock camera before it hands over
  int handback_frames = 10;  ///< [-] good frames of the master camera before it takes the clock back
  /// Synchronized overlapping stereo (5.1.1): the master's keyframe features matched left→right
  /// into one secondary camera's frame of the same instant (frontend/stereo_matcher.h).
  StereoMatcherOptions stereo;

  template <class V>
  void visitFields(V& v) {
    v("mode", mode,
      "secondary cameras: off (master only), synchronized (5.1.1), asynchronous (trail interpolation, 5.2)");
    v("interpolation", interpolation,
      "asynchronous: linear (5.4) or quadratic (5.5) trail interpolation, pose (App. F pose interpolation; "
      "window.solver: ceres), or imu (each frame at its own time, the keyframe state propagated with the IMU)");
    v("sync_tolerance_s", sync_tolerance_s, "[s] synchronized: largest stamp difference of one instant",
      Constraint::range(0.0, 0.1));
    v("max_frame_gap_s", max_frame_gap_s,
      "[s] asynchronous: largest gap between the frames interpolated from", Constraint::positive());
    v("interpolation_noise", interpolation_noise,
      "[bool] asynchronous: weight a pseudo-observation by its estimated interpolation error (next-order "
      "interpolant) added to the pixel noise");
    v("derotate", derotate,
      "[bool] asynchronous linear/quadratic: rotate each frame's observations to the keyframe's camera "
      "orientation with the gyro before interpolating (only the translational motion is interpolated)");
    v("handover", handover,
      "[bool] another camera takes over the keyframe clock while the clock camera tracks too little (no reset)");
    v("handover_frames", handover_frames, "[-] poor frames of the clock camera before it hands the clock over",
      Constraint::range(1, 1000));
    v("handback_frames", handback_frames, "[-] good frames of the master camera before it takes the clock back",
      Constraint::range(1, 1000));
    v.section("stereo", stereo, "synchronized stereo: master keyframe features matched left->right (5.1.1)");
  }
};

class PseudoKeyframeAssembler {
 public:
  /// secondary_cameras: the cam_ids of the cameras that may contribute pseudo-keyframes.
  PseudoKeyframeAssembler(const MultiCameraOptions& options, std::vector<int> secondary_cameras);

  /// A secondary camera's frame, stamped on the IMU clock, in stream order per camera (a dark
  /// frame: no features). Frames of other cameras are ignored.
  void addFrame(const FeatureFrame& frame);
  /// A master keyframe at t_ns (IMU clock): its pseudo-keyframes complete as the frames allow.
  /// clock_cam: the camera of the keyframe (the master, or the camera that took the keyframe
  /// clock over): its own entry is settled at once.
  void addKeyframe(Timestamp t_ns, int clock_cam = -1);
  /// Synchronized mode: a secondary camera has no frame at or after t_ns − sync_tolerance_s yet,
  /// so its frame of that instant may still come. Always false when asynchronous.
  /// (clock_cam's frames are not awaited.)
  bool awaits(Timestamp t_ns, int clock_cam = -1) const;
  /// The pseudo-keyframes completed since the last call (t_ns = the master keyframe's time,
  /// cam_id = the secondary camera; features sorted by id); keyframe order, then camera order.
  std::vector<FeatureFrame> takeReady();
  /// Forgets the keyframes still waiting (a back-end reset); the frames stay.
  void clearKeyframes();

  /// The rotation R_{c(to) c(from)} of camera cam_id between two times (IMU clock) — a bearing
  /// seen at `from` expressed in the camera at `to` — or nullopt when unknown (no IMU there).
  using CameraRotation = std::function<std::optional<Eigen::Quaterniond>(int cam_id, Timestamp from, Timestamp to)>;
  /// Installs the rotation source of MultiCameraOptions::derotate (without one: no derotation).
  void setCameraRotation(CameraRotation rotation) { rotation_ = std::move(rotation); }

  /// Buffered frames of camera index i (tests).
  size_t bufferedFrames(size_t i) const { return cams_.at(i).frames.size(); }

  /// The pseudo-keyframe at t from `frames` (stamps increasing) or why not: kWait (the bracket is
  /// not complete yet) or kNone (it never will be).
  enum class Outcome { kMade, kWait, kNone };
  /// rotation: MultiCameraOptions::derotate's source (null: none). *not_derotated (if given) is
  /// set when derotation was asked for but a bracketing frame's rotation was unknown (no IMU
  /// across it): that pseudo-keyframe is interpolated plain.
  static Outcome make(const MultiCameraOptions& options, const std::deque<FeatureFrame>& frames, Timestamp t,
                      FeatureFrame& out, const CameraRotation* rotation = nullptr, bool* not_derotated = nullptr);
  /// Pseudo-keyframes interpolated plain because their rotation was unknown (see make).
  size_t notDerotated() const { return not_derotated_; }

 private:
  struct Camera {
    int cam_id = 0;
    std::deque<FeatureFrame> frames;  // the latest frames, stamps increasing
  };
  struct Waiting {
    Timestamp t_ns = 0;
    std::vector<char> settled;  // per camera: made or given up
  };
  void update();
  void trim();

  MultiCameraOptions options_;
  std::vector<Camera> cams_;
  std::deque<Waiting> waiting_;
  std::vector<FeatureFrame> ready_;
  CameraRotation rotation_;
  size_t not_derotated_ = 0;
};

}  // namespace msvio
