#pragma once
/// @file Options of the odometry manager (odom/odometry_manager.h), in a header of their own so
/// that configuration code does not pull the manager in.

#include <array>

#include "msvio/aux/aux_options.h"
#include "msvio/core/params.h"
#include "msvio/odom/odometry_fsm.h"

namespace msvio {

/// When the auxiliary estimator and the state machine run (docs/aux.md): auto — when the rig has a
/// rangefinder; on — always (a rig without one is refused); off — never.
enum class AuxMode { kAuto, kOn, kOff };
constexpr std::array<EnumName<AuxMode>, 3> enumNames(AuxMode) {
  return {{{AuxMode::kAuto, "auto"}, {AuxMode::kOn, "on"}, {AuxMode::kOff, "off"}}};
}

/// The auxiliary odometry (4.3) and the state machine that switches to it (4.4.1); config
/// section `estimator.aux`.
struct AuxiliaryOdometryOptions {
  AuxMode mode = AuxMode::kAuto;
  OdometryFsmOptions fsm;
  AuxOptions estimator;

  template <class V>
  void visitFields(V& v) {
    v("mode", mode, "auxiliary estimator and odometry state machine: auto (with a rangefinder), on, off");
    v.section("fsm", fsm, "odometry state machine (4.4.1)");
    estimator.visitFields(v);
  }
};

/// Options of the odometry manager (config key `estimator.chain_segments`, kept there so that
/// existing configuration files load unchanged).
struct OdometryOptions {
  /// Publish every tracking segment in the first one's frame (thesis 4.4.2): at a
  /// re-initialization a 4-DOF transform (yaw + translation) puts the new segment's pose onto
  /// the IMU dead-reckoned pose from the end of the previous segment (after an IMU gap, which
  /// dead reckoning cannot cross, onto the last published pose). false: each segment in its own
  /// level frame.
  bool chain_segments = true;
  AuxiliaryOdometryOptions aux;

  template <class V>
  void visitFields(V& v) {
    v("chain_segments", chain_segments,
      "[bool] re-initialized segments continue the previous segment's frame (4-DOF, dead-reckoned)");
    v.section("aux", aux, "auxiliary estimator (4.3) and odometry state machine (4.4.1)");
  }
};

}  // namespace msvio
