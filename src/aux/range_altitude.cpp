// Tilt-corrected rangefinder altitude with jump rejection (aux/range_altitude.h, thesis 4.3.2).
#include "msvio/aux/range_altitude.h"

#include <cmath>

namespace msvio {
namespace {

Eigen::Matrix3d rotX(double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()).toRotationMatrix();
}
Eigen::Matrix3d rotY(double a) {
  return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix();
}
Eigen::Matrix3d dRotX(double a) {  // ∂R_x/∂a
  Eigen::Matrix3d d = Eigen::Matrix3d::Zero();
  d(1, 1) = -std::sin(a);
  d(1, 2) = -std::cos(a);
  d(2, 1) = std::cos(a);
  d(2, 2) = -std::sin(a);
  return d;
}
Eigen::Matrix3d dRotY(double a) {  // ∂R_y/∂a
  Eigen::Matrix3d d = Eigen::Matrix3d::Zero();
  d(0, 0) = -std::sin(a);
  d(0, 2) = std::cos(a);
  d(2, 0) = -std::cos(a);
  d(2, 2) = -std::sin(a);
  return d;
}

}  // namespace

const char* toString(RangeAltitude::Verdict v) {
  switch (v) {
    case RangeAltitude::Verdict::kAccepted:
      return "accepted";
    case RangeAltitude::Verdict::kNoReturn:
      return "no-return";
    case RangeAltitude::Verdict::kOutOfRange:
      return "out-of-range";
    case RangeAltitude::Verdict::kJump:
      return "jump";
    case RangeAltitude::Verdict::kGroundStep:
      return "ground-step";
  }
  return "unknown";
}

double tiltCorrectedAltitude(const Pose& T_ir, double r, double roll, double pitch, Eigen::RowVector3d* J) {
  const Eigen::Vector3d d_ir = T_ir.q * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d x = T_ir.p + r * d_ir;  // reflecting point in the IMU frame
  const Eigen::Matrix3d Rx = rotX(roll), Ry = rotY(pitch);
  if (J) {
    (*J)(0) = -(Ry * Rx * d_ir).z();
    (*J)(1) = -(Ry * dRotX(roll) * x).z();
    (*J)(2) = -(dRotY(pitch) * Rx * x).z();
  }
  return -(Ry * Rx * x).z();  // (4.37)
}

RangeAltitude::RangeAltitude(const RangeAltitudeOptions& options, const Pose& T_ir, double max_range_m,
                             double noise_std_m)
    : options_(options), T_ir_(T_ir), max_range_m_(max_range_m), noise_std_m_(noise_std_m) {}

void RangeAltitude::restart() {
  last_z_.reset();
  filtered_.reset();
  jumped_ = 0;
}

std::optional<AltitudeObservation> RangeAltitude::add(const RangeSample& s, double roll, double pitch,
                                                      Verdict* verdict,
                                                      const std::optional<AltitudeObservation>& predicted) {
  auto reject = [&](Verdict v) -> std::optional<AltitudeObservation> {
    if (verdict) *verdict = v;
    return std::nullopt;
  };
  if (!(s.range_m > 0.0)) return reject(Verdict::kNoReturn);
  if (s.range_m < options_.min_range_m || s.range_m > max_range_m_) return reject(Verdict::kOutOfRange);
  Eigen::RowVector3d J;
  const double z = tiltCorrectedAltitude(T_ir_, s.range_m, roll, pitch, &J);
  const double st = options_.sigma_tilt_rad;
  const double var = J(0) * J(0) * noise_std_m_ * noise_std_m_ + (J(1) * J(1) + J(2) * J(2)) * st * st;
  Verdict v = Verdict::kAccepted;
  // The filter's prediction in raw terms (before the ground offset).
  std::optional<double> z_pred;
  if (predicted) z_pred = predicted->z - ground_offset_;
  if (last_z_) {
    auto within = [&](double z_ref, Timestamp t_ref) {
      const double dt = std::max(0.0, toSec(s.t_ns - t_ref));
      return std::abs(z - z_ref) <= options_.max_jump_m + options_.max_vertical_speed_m_s * dt;
    };
    bool near_accepted = within(*last_z_, last_t_ns_);
    if (z_pred) {
      const double gate = std::max(options_.min_gate_m, options_.gate_sigmas * std::sqrt(var + predicted->var));
      near_accepted = std::abs(z - *z_pred) <= gate;
    }
    // A reading that agrees with the jumped level continues it, else one away from the accepted
    // level starts one. With the filter's prediction a reading near it ends a jump first (so an
    // outlier does not start a "level" that the good readings after it continue); without it the
    // worst-case bound from the last accepted reading grows with every rejected one, and would.
    const bool continues = jumped_ > 0 && within(jumped_z_, jumped_t_ns_);
    if (z_pred ? !near_accepted : continues || !near_accepted) {
      if (!continues) {
        jumped_ = 1;  // a jump away from the accepted level (and from an earlier jumped level)
        jumped_z_ = z;
        jumped_t_ns_ = s.t_ns;
        jumped_sum_ = z;
        jumped_pred_ = z_pred;
        return reject(Verdict::kJump);
      }
      // The jumped readings agree with each other: a new level, or still an object below.
      ++jumped_;
      jumped_z_ = z;
      jumped_t_ns_ = s.t_ns;
      jumped_sum_ += z;
      if (jumped_ < options_.jump_accept_samples) return reject(Verdict::kJump);
      // The ground moved under the sensor: keep the altitude continuous. With the filter's
      // prediction: the step is the prediction at the first jumped reading (the filter coasts on
      // the IMU while the readings are rejected, and drifts) against the jumped readings' mean
      // (assumes no vertical motion during the wait: an error of v_z · jump_accept_samples / (2
      // rate)); else the last accepted reading against this one.
      ground_offset_ += jumped_pred_ ? *jumped_pred_ - jumped_sum_ / jumped_ : *last_z_ - z;
      filtered_.reset();
      v = Verdict::kGroundStep;
    }
  }
  jumped_ = 0;
  last_z_ = z;
  last_t_ns_ = s.t_ns;
  const double zg = z + ground_offset_;
  filtered_ = filtered_ ? options_.lowpass_alpha * zg + (1.0 - options_.lowpass_alpha) * *filtered_ : zg;
  if (verdict) *verdict = v;
  AltitudeObservation out;
  out.t_ns = s.t_ns;
  out.z = *filtered_;
  out.var = var;
  return out;
}

}  // namespace msvio
