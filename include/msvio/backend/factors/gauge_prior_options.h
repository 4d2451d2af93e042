#pragma once
/// @file Parameters of the gauge prior (factors/gauge_prior.h, thesis 4.2.3).

#include <array>

#include "msvio/core/params.h"

namespace msvio {

/// What the gauge prior's fourth row pins (factors/gauge_prior.h).
enum class GaugeYaw {
  kAuto,     ///< zyx when the gauge pose's body z axis is within 45° of the vertical, else heading
  kZyx,      ///< the ZYX Euler yaw atan2(R_10, R_00) of the body (thesis 4.7, A.40)
  kHeading,  ///< the heading: the turn about the world vertical relative to q_0
};
constexpr std::array<EnumName<GaugeYaw>, 3> enumNames(GaugeYaw) {
  return {{{GaugeYaw::kAuto, "auto"}, {GaugeYaw::kZyx, "zyx"}, {GaugeYaw::kHeading, "heading"}}};
}

/// Which keyframe of the initial window the gauge prior holds (docs/backend.md, "Consistency",
/// "The gauge is the first published state").
enum class GaugeKeyframe {
  kOldest,  ///< the first keyframe of the initial window (thesis 4.2.3); never published
  kNewest,  ///< the newest keyframe of the initial window: the first state the estimator publishes
};
constexpr std::array<EnumName<GaugeKeyframe>, 2> enumNames(GaugeKeyframe) {
  return {{{GaugeKeyframe::kOldest, "oldest"}, {GaugeKeyframe::kNewest, "newest"}}};
}

/// Parameters of the gauge prior.
struct GaugePriorOptions {
  double sigma_position = 0.01;  ///< σ_x0 = σ_y0 = σ_z0 [m] (4.5)
  double sigma_yaw = 1e-4;       ///< σ_ψ0 [rad] (4.6)
  /// zyx: the thesis' yaw of the body, which for a body far from level is not the unobservable
  /// heading — an x-up IMU (EuRoC: pitch ≈ 67°) has ZYX yaw mix in tilt, so pinning it ties the
  /// heading to the tilt estimate; heading: the rotation about the world vertical (any mounting;
  /// the same to first order for a level body); auto: the thesis' zyx for a level-mounted body,
  /// heading otherwise (docs/backend.md "Gauge prior").
  GaugeYaw yaw = GaugeYaw::kAuto;
  /// The keyframe whose position and yaw the prior fixes. Every choice fixes the same 4-DOF
  /// freedom (4.2); the published covariance is the uncertainty relative to that keyframe.
  /// `newest` makes it relative to the first published state, the pose a first-pose alignment
  /// (H.4-H.6) ties the ground truth to (set by config/sim_realistic.yaml and euroc_mono.yaml;
  /// docs/backend.md "The gauge is the first published state" for why it is not the default).
  GaugeKeyframe keyframe = GaugeKeyframe::kOldest;

  template <class V>
  void visitFields(V& v) {
    v("sigma_position", sigma_position, "[m] gauge prior standard deviation of the first position",
      Constraint::positive());
    v("sigma_yaw", sigma_yaw, "[rad] gauge prior standard deviation of the first yaw",
      Constraint::positive());
    v("yaw", yaw,
      "what the yaw row pins: zyx (the body's ZYX Euler yaw, thesis 4.7), heading (the turn about the "
      "world vertical; for a body far from level, e.g. an x-up IMU) or auto (zyx when the first pose's body "
      "z axis is within 45 deg of the vertical, else heading)");
    v("keyframe", keyframe,
      "keyframe of the initial window the gauge prior holds: oldest (thesis 4.2.3) or newest (the first "
      "published state, so the published covariance is relative to it)");
  }
};

}  // namespace msvio
