// The odometry state machine (odom/odometry_fsm.h, thesis 4.4.1).
#include "msvio/odom/odometry_fsm.h"

#include <fmt/format.h>

namespace msvio {

const char* toString(OdometryState s) {
  const char* n = enumName(s);
  return n ? n : "unknown";
}

OdometrySource OdometryStateMachine::activeSource() const {
  switch (state_) {
    case OdometryState::kRest:
    case OdometryState::kNonIdeal:
      return OdometrySource::kAux;
    case OdometryState::kNominal:
    case OdometryState::kPreRest:
    case OdometryState::kPreNonIdeal:
      return OdometrySource::kWindow;
  }
  return OdometrySource::kAux;
}

void OdometryStateMachine::enter(OdometryState next, Timestamp t_ns, const std::string& why, FsmActions& a) {
  if (emit_) emit_(t_ns, fmt::format("odometry state {} -> {}: {}", toString(state_), toString(next), why));
  state_ = next;
  ++transitions_;
  a.changed = true;
  rest_since_.reset();
  primary_since_.reset();
  switch (next) {
    case OdometryState::kRest:
      a.restart_primary = true;
      break;
    case OdometryState::kNominal:
      a.stop_aux = true;
      break;
    case OdometryState::kPreRest:
    case OdometryState::kPreNonIdeal:
      a.start_aux = true;
      break;
    case OdometryState::kNonIdeal:
      break;
  }
}

bool OdometryStateMachine::safe(const FsmInput& in, std::string* why) const {
  if (!in.agreement) return false;
  const SourceAgreement& g = *in.agreement;
  const bool ok = g.velocity_diff_m_s < options_.max_velocity_diff_m_s &&
                  g.roll_diff_rad < options_.max_tilt_diff_rad && g.pitch_diff_rad < options_.max_tilt_diff_rad;
  if (why) {
    *why = fmt::format("velocity difference {:.3f} m/s, roll {:.2f} deg, pitch {:.2f} deg", g.velocity_diff_m_s,
                       g.roll_diff_rad * 180.0 / M_PI, g.pitch_diff_rad * 180.0 / M_PI);
  }
  return ok;
}

FsmActions OdometryStateMachine::step(const FsmInput& in) {
  FsmActions a;
  const double range = in.range_m.value_or(0.0);
  switch (state_) {
    case OdometryState::kRest: {
      if (in.range_m && range > options_.takeoff_range_m) {
        enter(OdometryState::kNonIdeal, in.t_ns,
              fmt::format("takeoff (range {:.3f} m > {:.3f} m)", range, options_.takeoff_range_m), a);
      } else if (in.gyro_norm_rad_s > options_.takeoff_gyro_rad_s) {
        enter(OdometryState::kNonIdeal, in.t_ns,
              fmt::format("takeoff (angular rate {:.3f} rad/s > {:.3f} rad/s)", in.gyro_norm_rad_s,
                          options_.takeoff_gyro_rad_s),
              a);
      }
      break;
    }
    case OdometryState::kNonIdeal: {
      const bool at_rest = in.range_m && range < options_.rest_range_m && in.gyro_norm_rad_s < options_.rest_gyro_rad_s;
      if (!at_rest) {
        rest_since_.reset();
      } else if (!rest_since_) {
        rest_since_ = in.t_ns;
      }
      if (!in.primary_tracking || in.primary_failed) primary_since_.reset();
      if (in.primary_tracking && !in.primary_failed && !primary_since_) primary_since_ = in.t_ns;
      std::string why;
      if (rest_since_ && toSec(in.t_ns - *rest_since_) >= options_.rest_dwell_s) {
        enter(OdometryState::kRest, in.t_ns,
              fmt::format("at rest (range {:.3f} m, angular rate {:.3f} rad/s for {:.2f} s)", range,
                          in.gyro_norm_rad_s, options_.rest_dwell_s),
              a);
      } else if (primary_since_ && safe(in, &why)) {
        enter(OdometryState::kNominal, in.t_ns, "the primary is safe (" + why + ")", a);
      } else if (primary_since_ && toSec(in.t_ns - *primary_since_) > options_.reinit_timeout_s) {
        (void)safe(in, &why);
        if (emit_) {
          emit_(in.t_ns, fmt::format("odometry state non-ideal: the primary has not been safe for {:.1f} s ({}); "
                                     "re-initializing it",
                                     options_.reinit_timeout_s, in.agreement ? why : "no auxiliary state"));
        }
        a.restart_primary = true;
        primary_since_.reset();
      }
      break;
    }
    case OdometryState::kNominal: {
      if (in.primary_failed || !in.primary_tracking) {
        enter(OdometryState::kPreNonIdeal, in.t_ns, "the primary failed", a);
      } else if (in.range_m && range < options_.landing_range_m) {
        enter(OdometryState::kPreRest, in.t_ns,
              fmt::format("landing (range {:.3f} m < {:.3f} m)", range, options_.landing_range_m), a);
      }
      break;
    }
    case OdometryState::kPreRest:
      if (in.aux_running) enter(OdometryState::kRest, in.t_ns, "the auxiliary estimator is running", a);
      break;
    case OdometryState::kPreNonIdeal:
      if (in.aux_running) enter(OdometryState::kNonIdeal, in.t_ns, "the auxiliary estimator is running", a);
      break;
  }
  return a;
}

}  // namespace msvio
