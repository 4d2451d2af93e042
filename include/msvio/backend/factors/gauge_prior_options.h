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
  }
};

}  // namespace msvio
