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
  /// The downward camera whose tracks give the flow velocity (4.3.1): a camera index, or −1 —
  /// the master camera when it looks down, else the lowest-index camera that does (optical axis
  /// within 30° of the body's −z). A camera other than the master gets a front-end of its own
  /// that feeds only the auxiliary estimator (with multicamera.mode off the window never sees it):
  /// the thesis' rig, a forward camera for the primary and a downward one for the auxiliary.
  int flow_camera = -1;
  /// Keep the auxiliary UKF running while the primary is published (nominal) instead of stopping
  /// it (Table 4.1): a primary failure then switches to the auxiliary on the next IMU sample, with
  /// the UKF's own flow-corrected velocity, instead of restarting it from the primary's velocity —
  /// dead-reckoned since the last keyframe once a failure is detected — and waiting ready_after_s
  /// for it (docs/aux.md, the mid-air failure flight). Landing (pre-rest) restarts it as in the
  /// table either way. Costs the UKF's IMU step while nominal (bench/bench_aux.cpp).
  bool standby = true;
  OdometryFsmOptions fsm;
  AuxOptions estimator;

  template <class V>
  void visitFields(V& v) {
    v("mode", mode, "auxiliary estimator and odometry state machine: auto (with a rangefinder), on, off");
    v("flow_camera", flow_camera,
      "[-] downward camera of the flow velocity (4.3.1); -1: the master if it looks down, else the first "
      "that does",
      Constraint::range(-1, 64));
    v("standby", standby,
      "[bool] keep the auxiliary UKF running while nominal (a failure switches at once; Table 4.1 stops it)");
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
