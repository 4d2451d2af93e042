#pragma once
/// @file The odometry state machine (thesis 4.4.1, Table 4.1, Figs. 4.7-4.8): which estimator
/// runs and which one's odometry is published.
///
///   state          active source   on entry                      persistent
///   rest           auxiliary       restart (stop) the primary    clamp aux yaw and x, y
///   non-ideal      auxiliary       unclamp the auxiliary         primary and auxiliary run
///   nominal        primary         stop the auxiliary
///   pre-rest       primary         (re)start the auxiliary
///   pre-nonideal   primary         (re)start the auxiliary
///
/// Transitions (Fig. 4.7):
///   rest → non-ideal          takeoff: range > takeoff_range_m or |ω| > takeoff_gyro_rad_s
///   non-ideal → rest          landed: range < rest_range_m and |ω| < rest_gyro_rad_s for rest_dwell_s
///   non-ideal → nominal       the primary is initialized and safe: |Δv| < max_velocity_diff_m_s,
///                             |Δroll|, |Δpitch| < max_tilt_diff_rad (primary vs auxiliary)
///   non-ideal (stays)         the primary initialized but was not safe for reinit_timeout_s: its
///                             initialization is restarted (Fig. 4.8)
///   nominal → pre-rest        landing: range < landing_range_m
///   nominal → pre-nonideal    the primary failed (its failure checks, Table 4.2: estimator.failure)
///   pre-rest → rest, pre-nonideal → non-ideal   the auxiliary estimator is running again
/// Every transition, and every re-initialization it orders, is an event. The machine is pure
/// logic on scripted inputs; the caller (the back-end stage) carries out the actions.

#include <array>
#include <functional>
#include <optional>
#include <string>

#include "msvio/core/params.h"
#include "msvio/core/time.h"
#include "msvio/odom/odometry_source.h"

namespace msvio {

enum class OdometryState { kRest, kNonIdeal, kNominal, kPreRest, kPreNonIdeal };
constexpr std::array<EnumName<OdometryState>, 5> enumNames(OdometryState) {
  return {{{OdometryState::kRest, "rest"},
           {OdometryState::kNonIdeal, "non-ideal"},
           {OdometryState::kNominal, "nominal"},
           {OdometryState::kPreRest, "pre-rest"},
           {OdometryState::kPreNonIdeal, "pre-nonideal"}}};
}
const char* toString(OdometryState s);

/// Thresholds of the state machine (4.4.1). The primary's failure thresholds (Table 4.2) are the
/// back-end's (`estimator.failure`).
struct OdometryFsmOptions {
  double takeoff_range_m = 0.25;       ///< range above which the vehicle has taken off [m]
  double takeoff_gyro_rad_s = 0.6;     ///< |ω| above which the vehicle has taken off [rad/s]
  double rest_range_m = 0.2;           ///< range below which (with |ω|) the vehicle is at rest [m]
  double rest_gyro_rad_s = 0.1;        ///< |ω| below which (with the range) it is at rest [rad/s]
  double rest_dwell_s = 0.5;           ///< how long both must hold [s]
  double landing_range_m = 0.2;        ///< range below which a tracking vehicle is landing [m]
  double max_velocity_diff_m_s = 0.1;  ///< primary is safe: body-frame velocity difference [m/s]
  double max_tilt_diff_rad = 0.035;    ///< primary is safe: roll and pitch differences [rad]
  double reinit_timeout_s = 3.0;       ///< initialized but unsafe this long: re-initialize [s]
  /// Without a rangefinder (the depth-aided auxiliary velocity, 7.5; docs/aux.md) the range input
  /// of the thresholds above is the auxiliary altitude above the first start (integrated from the
  /// depth velocity's z) plus this: the range a downward rangefinder would read at rest [m].
  double rangeless_ground_range_m = 0.12;

  template <class V>
  void visitFields(V& v) {
    v("takeoff_range_m", takeoff_range_m, "[m] range above which takeoff is detected", Constraint::positive());
    v("takeoff_gyro_rad_s", takeoff_gyro_rad_s, "[rad/s] angular rate above which takeoff is detected",
      Constraint::positive());
    v("rest_range_m", rest_range_m, "[m] range below which (and the rate) the vehicle is at rest",
      Constraint::positive());
    v("rest_gyro_rad_s", rest_gyro_rad_s, "[rad/s] angular rate below which (and the range) it is at rest",
      Constraint::positive());
    v("rest_dwell_s", rest_dwell_s, "[s] how long the rest conditions must hold", Constraint::nonNegative());
    v("landing_range_m", landing_range_m, "[m] range below which a tracking vehicle is landing",
      Constraint::positive());
    v("rangeless_ground_range_m", rangeless_ground_range_m,
      "[m] without a rangefinder: the range input is the auxiliary altitude above its start plus this",
      Constraint::nonNegative());
    v("max_velocity_diff_m_s", max_velocity_diff_m_s, "[m/s] primary is safe: velocity difference to the auxiliary",
      Constraint::positive());
    v("max_tilt_diff_rad", max_tilt_diff_rad, "[rad] primary is safe: roll and pitch differences",
      Constraint::positive());
    v("reinit_timeout_s", reinit_timeout_s, "[s] initialized but not safe this long: re-initialize",
      Constraint::positive());
  }
};

/// How far the primary's odometry is from the auxiliary's (frame-independent quantities).
struct SourceAgreement {
  double velocity_diff_m_s = 0.0;  ///< |R_pᵀ v_p − R_aᵀ v_a| (body-frame velocities) [m/s]
  double roll_diff_rad = 0.0;      ///< |φ_p − φ_a| [rad]
  double pitch_diff_rad = 0.0;     ///< |θ_p − θ_a| [rad]
};

/// What the machine sees at one instant.
struct FsmInput {
  Timestamp t_ns = 0;
  std::optional<double> range_m;    ///< latest valid downward range (none: no reading yet) [m]
  double gyro_norm_rad_s = 0.0;     ///< |ω| of the latest IMU sample [rad/s]
  bool aux_running = false;         ///< the auxiliary UKF is initialized (AuxEstimator::ready)
  bool primary_tracking = false;    ///< the primary is initialized and publishing
  bool primary_failed = false;      ///< the primary failed since the last step
  std::optional<SourceAgreement> agreement;  ///< when both sources have a state
};

/// What the caller must do after a step (entry actions of Table 4.1).
struct FsmActions {
  bool restart_primary = false;  ///< reset the primary (entering rest, or the re-init timeout)
  bool start_aux = false;        ///< (re)start the auxiliary estimator (pre-rest, pre-nonideal)
  bool stop_aux = false;         ///< shut the auxiliary estimator down (nominal)
  bool changed = false;          ///< the state changed
};

class OdometryStateMachine {
 public:
  using EventSink = std::function<void(Timestamp, const std::string&)>;

  explicit OdometryStateMachine(const OdometryFsmOptions& options) : options_(options) {}
  void setEventSink(EventSink sink) { emit_ = std::move(sink); }

  /// Advances the machine with the inputs at one instant (at most one transition per step).
  FsmActions step(const FsmInput& in);

  OdometryState state() const { return state_; }
  /// The source whose odometry is published (Table 4.1).
  OdometrySource activeSource() const;
  /// The primary gets keyframes (all states but rest, 4.4.1).
  bool primaryEnabled() const { return state_ != OdometryState::kRest; }
  /// The auxiliary estimator runs (all states but nominal).
  bool auxEnabled() const { return state_ != OdometryState::kNominal; }
  /// Hold the auxiliary odometry's yaw and horizontal position (rest).
  bool auxClamped() const { return state_ == OdometryState::kRest; }
  int transitions() const { return transitions_; }

 private:
  void enter(OdometryState next, Timestamp t_ns, const std::string& why, FsmActions& a);
  bool safe(const FsmInput& in, std::string* why) const;

  OdometryFsmOptions options_;
  OdometryState state_ = OdometryState::kRest;
  std::optional<Timestamp> rest_since_;     // rest conditions hold since (non-ideal)
  std::optional<Timestamp> primary_since_;  // primary tracking since (non-ideal)
  int transitions_ = 0;
  EventSink emit_;
};

}  // namespace msvio
