#pragma once
/// @file Options of the odometry manager (odom/odometry_manager.h), in a header of their own so
/// that configuration code does not pull the manager in.

#include <array>

#include "msvio/aux/aux_options.h"
#include "msvio/aux/stillness.h"
#include "msvio/core/params.h"
#include "msvio/frontend/depth_lookup.h"
#include "msvio/odom/odometry_fsm.h"

namespace msvio {

/// When the auxiliary estimator and the state machine run (docs/aux.md): auto — when the rig has a
/// rangefinder; on — always (a rig without one is refused); off — never.
enum class AuxMode { kAuto, kOn, kOff };
constexpr std::array<EnumName<AuxMode>, 3> enumNames(AuxMode) {
  return {{{AuxMode::kAuto, "auto"}, {AuxMode::kOn, "on"}, {AuxMode::kOff, "off"}}};
}

/// Where the auxiliary velocity comes from (docs/aux.md, "Depth-aided velocity (7.5)"):
/// planar_flow — the downward camera's planar-ground flow scaled by the rangefinder (4.3.1);
/// depth — depth-aided 3D-2D correspondences of a camera with a registered depth stream (7.3,
/// 7.5); auto — depth when the rig has a depth stream (dataset.use_depth and a depthN/ folder),
/// else planar_flow.
enum class AuxVelocitySource { kAuto, kPlanarFlow, kDepth };
constexpr std::array<EnumName<AuxVelocitySource>, 3> enumNames(AuxVelocitySource) {
  return {{{AuxVelocitySource::kAuto, "auto"},
           {AuxVelocitySource::kPlanarFlow, "planar_flow"},
           {AuxVelocitySource::kDepth, "depth"}}};
}

/// Rest without a rangefinder (docs/aux.md, "Rest without a rangefinder"; not in the thesis):
/// when the auxiliary estimator does not run (no rangefinder, or mode off), the final stream is
/// published from the first IMU sample — a held pose while the IMU is still (aux/stillness.h),
/// the primary once it tracks and the vehicle moves, and in between IMU dead reckoning from the
/// held pose. Config section `estimator.aux.rest`.
struct RestModeOptions {
  /// Run it (with a rangefinder the auxiliary estimator's own rest state does this).
  bool enabled = false;
  StillnessOptions stillness;
  /// A rest is entered again (after motion) only while the output's speed is below this and the
  /// output's acceleration (each half of the stillness window) within the stillness bound [m/s];
  /// the first rest begins with the first sample (the vehicle starts still, as Table 4.1's rest).
  double max_speed_m_s = 0.02;
  /// IMU dead reckoning from the held pose after the rest, before the primary tracks, at most
  /// this long; then no rows until the primary [s].
  double max_dead_reckoning_s = 1.5;
  /// Reported σ of the held position and velocity (the hold promises the position; these keep the
  /// covariance positive definite) [m], [m/s].
  double sigma_position_m = 1e-3;
  double sigma_velocity_m_s = 0.01;

  template <class V>
  void visitFields(V& v) {
    v("enabled", enabled,
      "[bool] without a rangefinder: publish a held pose while the IMU is still, from the first sample");
    v.section("stillness", stillness, "IMU stillness test");
    v("max_speed_m_s", max_speed_m_s, "[m/s] a rest is entered again only below this output speed",
      Constraint::positive());
    v("max_dead_reckoning_s", max_dead_reckoning_s,
      "[s] IMU dead reckoning from the held pose before the primary tracks, at most", Constraint::nonNegative());
    v("sigma_position_m", sigma_position_m, "[m] reported sigma of the held position", Constraint::positive());
    v("sigma_velocity_m_s", sigma_velocity_m_s, "[m/s] reported sigma of the held (zero) velocity",
      Constraint::positive());
  }
};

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
  /// The auxiliary velocity's source. With depth, the camera is flow_camera when it is ≥ 0 (it
  /// must have a depth stream; any orientation), else the master when it has one, else the
  /// lowest-index camera that has one; it needs no rangefinder (mode on runs the auxiliary
  /// estimator without one, the altitude then integrated from the depth velocity).
  AuxVelocitySource velocity_source = AuxVelocitySource::kAuto;
  /// How the depth image gives each tracked feature of that camera its depth.
  DepthLookupOptions depth_image;
  /// Keep the auxiliary UKF running while the primary is published (nominal) instead of stopping
  /// it (Table 4.1): a primary failure then switches to the auxiliary on the next IMU sample, with
  /// the UKF's own flow-corrected velocity, instead of restarting it from the primary's velocity —
  /// dead-reckoned since the last keyframe once a failure is detected — and waiting ready_after_s
  /// for it (docs/aux.md, the mid-air failure flight). Landing (pre-rest) restarts it as in the
  /// table either way. Costs the UKF's IMU step while nominal (bench/bench_aux.cpp).
  bool standby = true;
  OdometryFsmOptions fsm;
  AuxOptions estimator;
  RestModeOptions rest;

  template <class V>
  void visitFields(V& v) {
    v("mode", mode,
      "auxiliary estimator and odometry state machine: auto (with a rangefinder), on (without one: needs the "
      "depth velocity), off");
    v("flow_camera", flow_camera,
      "[-] downward camera of the flow velocity (4.3.1); -1: the master if it looks down, else the first "
      "that does",
      Constraint::range(-1, 64));
    v("velocity_source", velocity_source,
      "auxiliary velocity: auto (depth when a depth stream is read, else planar_flow), planar_flow (4.3.1), "
      "depth (7.5)");
    v.section("depth_image", depth_image, "feature depths from the registered depth image (7.3)");
    v("standby", standby,
      "[bool] keep the auxiliary UKF running while nominal (a failure switches at once; Table 4.1 stops it)");
    v.section("fsm", fsm, "odometry state machine (4.4.1)");
    v.section("rest", rest, "rest without a rangefinder (held pose from the IMU's stillness)");
    estimator.visitFields(v);
  }
};

/// Whether the velocity comes from depth, given whether the rig has a depth stream.
inline bool auxUsesDepth(const AuxiliaryOdometryOptions& o, bool has_depth) {
  return o.velocity_source == AuxVelocitySource::kDepth ||
         (o.velocity_source == AuxVelocitySource::kAuto && has_depth);
}
/// Whether the auxiliary estimator runs (Estimator::create): with a rangefinder unless off; without
/// one only when on and the velocity comes from depth (7.5). And whether the range-less rest mode does.
inline bool auxRuns(const AuxiliaryOdometryOptions& o, bool has_rangefinder, bool has_depth = false) {
  if (o.mode == AuxMode::kOff) return false;
  return has_rangefinder || (o.mode == AuxMode::kOn && has_depth && auxUsesDepth(o, has_depth));
}
inline bool restModeRuns(const AuxiliaryOdometryOptions& o, bool has_rangefinder, bool has_depth = false) {
  return o.rest.enabled && !auxRuns(o, has_rangefinder, has_depth);
}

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
