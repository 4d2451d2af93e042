#pragma once
/// @file The predicted poses of the upcoming window's keyframes (thesis 6.1.3: "near-term pose
/// predictions for all keyframes in the upcoming sliding window").
///
/// The thesis interpolates a planner's reference (6.1.2 assumes the platform tracks it; 6.4 used
/// ground truth offline). A MotionPredictor gives the body poses at the future keyframe times:
/// ReferenceTrajectoryPredictor from a caller's reference (a planner's next seconds), and, when none
/// is given, ConstantVelocityPredictor, which continues the newest window state's velocity and
/// body rate.

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "msvio/core/pose.h"
#include "msvio/core/status.h"
#include "msvio/core/time.h"
#include "msvio/imu/propagator.h"

namespace msvio {
class SlidingWindow;
}

namespace msvio::selection {

/// Body rate ω_b [rad/s] that turns `older` into `newer` at a constant rate: Log(q_oᵀ q_n) / Δt
/// (zero when Δt ≤ 0).
Eigen::Vector3d constantBodyRate(const NavState& older, const NavState& newer);

/// Constant velocity and constant body rate from `newest`: p(t) = p + v τ, q(t) = q ⊗ Exp(ω_b τ),
/// τ = t − t_newest [s].
std::vector<Pose> extrapolateConstantVelocity(const NavState& newest, const Eigen::Vector3d& omega_b,
                                              const std::vector<Timestamp>& times);

class MotionPredictor {
 public:
  virtual ~MotionPredictor() = default;
  /// Body (window frame, i.e. IMU) poses T_wb in the window's world frame at `times` [ns], which
  /// follow the newest keyframe.
  virtual std::vector<Pose> predict(const SlidingWindow& window,
                                    const std::vector<Timestamp>& times) const = 0;
};

/// The newest window state's velocity and the rate between the two newest keyframes, continued.
class ConstantVelocityPredictor final : public MotionPredictor {
 public:
  std::vector<Pose> predict(const SlidingWindow& window, const std::vector<Timestamp>& times) const override;
};

/// A caller's reference trajectory: `reference(t)` is the planned body pose T_wb at t, or nullopt
/// where it has none (that time falls back to constant velocity). Without alignment the reference
/// is in the window's world frame. With `align_at_newest` it may be in any gravity-aligned frame:
/// each prediction maps it by the yaw rotation and translation that put its pose at the newest
/// keyframe's time onto the newest window state (the thesis' 4-DOF continuity, 6.4); where the
/// reference does not cover that time, every pose falls back to constant velocity.
class ReferenceTrajectoryPredictor final : public MotionPredictor {
 public:
  using Reference = std::function<std::optional<Pose>(Timestamp)>;
  explicit ReferenceTrajectoryPredictor(Reference reference, bool align_at_newest = false)
      : reference_(std::move(reference)), align_(align_at_newest) {}
  std::vector<Pose> predict(const SlidingWindow& window, const std::vector<Timestamp>& times) const override;

 private:
  Reference reference_;
  bool align_ = false;
};

/// The pose of a time-sorted trajectory at t: positions linear, rotations slerped between the two
/// bracketing poses; nullopt outside [first, last] stamp.
std::optional<Pose> interpolatePose(const Trajectory& trajectory, Timestamp t);

/// The 4-DOF transform (rotation about z by the yaw of R_to R_fromᵀ, then the translation) that
/// takes pose `from` onto pose `to` in position and heading.
Pose yawPositionAlignment(const Pose& from, const Pose& to);

/// A ReferenceTrajectoryPredictor (aligned at the newest keyframe) over the TUM file `path`:
/// errors name the file — unreadable or malformed (io::readTumTrajectory), fewer than 2 poses, stamps
/// not strictly increasing.
Result<std::shared_ptr<const MotionPredictor>> loadReferenceTrajectory(const std::string& path);

}  // namespace msvio::selection
