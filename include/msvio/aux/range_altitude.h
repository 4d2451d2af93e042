#pragma once
/// @file Altitude from the downward rangefinder (thesis 4.3.2), corrected for tilt, with
/// rejection of range jumps.
///
/// Tilt correction (4.36)-(4.37), for any mounting: the sensor at p_ir in the IMU frame measures
/// along its +z axis d_ir = R_ir e3, so the reflecting point is p_wi + R_wi (p_ir + r d_ir). On
/// level ground at height 0 the IMU's altitude is
///   z_alt = −e3ᵀ R(φ, θ) (p_ir + r d_ir),   R(φ, θ) = R_y(θ) R_x(φ)                      (4.37)
/// (yaw drops out: the z row of R_z(ψ) M is the z row of M). For the thesis' mounting (pointing
/// along −z_i, p_ir = [0, 0, −z_offset]) this is r cos φ cos θ + z_offset cos φ cos θ ≈ (4.37).
/// Its variance is J diag(σ_r², σ_φ², σ_θ²) Jᵀ with J = ∂z_alt/∂(r, φ, θ) (checked against central
/// differences in tests/aux/test_range_altitude.cpp).
///
/// Outliers: a reading without a return (r ≤ 0), outside [min_range_m, max_range], or whose
/// altitude moves from the last accepted one by more than max_jump_m + max_vertical_speed·Δt (with
/// the filter's prediction given: whose innovation fails the gate) is rejected — a jump (a spurious return, an object passing below). Jumped readings that agree
/// with each other (the same bound between consecutive ones) form a new level; after
/// jump_accept_samples of them the ground itself moved (a step in the floor): the ground offset
/// absorbs the step so that the altitude stays continuous (up to the vertical motion during the
/// wait, ~v · jump_accept_samples / rate), and the new level is used from then on. A reading back
/// near the accepted level ends the jump. An optional first-order low-pass (alpha < 1) smooths accepted
/// readings (4.3.2, last sentence).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>

#include "msvio/core/measurements.h"
#include "msvio/core/params.h"
#include "msvio/core/pose.h"

namespace msvio {

struct RangeAltitudeOptions {
  double min_range_m = 0.02;           ///< shorter readings are invalid [m]
  double max_jump_m = 0.10;            ///< altitude change between readings beyond the motion bound [m]
  double max_vertical_speed_m_s = 3.0; ///< motion bound on the altitude change [m/s]
  int jump_accept_samples = 10;        ///< consistent jumped readings that move the ground level [-]
  /// Innovation gate against the filter's predicted altitude (RangeAltitude::add's `predicted`).
  double gate_sigmas = 5.0;            ///< [σ of the innovation]
  double min_gate_m = 0.05;            ///< [m]
  double lowpass_alpha = 1.0;          ///< weight of a new reading in the low-pass (1: none) [-]
  double sigma_tilt_rad = 0.01;        ///< roll / pitch uncertainty in the altitude variance [rad]

  template <class V>
  void visitFields(V& v) {
    v("min_range_m", min_range_m, "[m] shorter range readings are invalid", Constraint::nonNegative());
    v("max_jump_m", max_jump_m, "[m] altitude change between readings (beyond the speed bound) rejected as a jump",
      Constraint::positive());
    v("max_vertical_speed_m_s", max_vertical_speed_m_s, "[m/s] vertical speed bound of the jump test",
      Constraint::nonNegative());
    v("gate_sigmas", gate_sigmas, "[-] innovation gate of a range reading against the UKF's predicted altitude",
      Constraint::positive());
    v("min_gate_m", min_gate_m, "[m] smallest innovation gate of a range reading", Constraint::nonNegative());
    v("jump_accept_samples", jump_accept_samples,
      "[-] consistent jumped readings after which the ground level moves (a floor step)", Constraint::range(1, 1000));
    v("lowpass_alpha", lowpass_alpha, "[-] low-pass weight of a new range reading (1: no filter)",
      Constraint::range(0.01, 1.0));
    v("sigma_tilt_rad", sigma_tilt_rad, "[rad] roll/pitch uncertainty in the altitude variance",
      Constraint::nonNegative());
  }
};

/// One altitude observation (4.45): the IMU's height above the takeoff ground [m] and its variance.
struct AltitudeObservation {
  Timestamp t_ns = 0;
  double z = 0.0;    ///< [m]
  double var = 0.0;  ///< [m²]
};

/// z_alt of (4.37) for range r [m], roll φ, pitch θ [rad]; J (optional) = ∂z_alt/∂(r, φ, θ).
double tiltCorrectedAltitude(const Pose& T_ir, double r, double roll, double pitch,
                             Eigen::RowVector3d* J = nullptr);

class RangeAltitude {
 public:
  enum class Verdict { kAccepted, kNoReturn, kOutOfRange, kJump, kGroundStep };

  /// T_ir: the rangefinder in the IMU frame; max_range_m, noise_std_m from its calibration.
  RangeAltitude(const RangeAltitudeOptions& options, const Pose& T_ir, double max_range_m, double noise_std_m);

  /// The altitude observation of reading s at attitude (roll, pitch), or none when the reading is
  /// rejected; `verdict` says why.
  /// predicted: the filter's altitude now and its variance (the auxiliary UKF's, in this class's
  /// terms: above the takeoff ground, ground offset included), where it runs. The jump test is
  /// then an innovation gate, |z − z_pred| ≤ max(min_gate_m, gate_sigmas √(var + var_pred)) —
  /// motion and gaps are in the prediction — and a floor step is measured against it. Without
  /// it: the worst-case bound max_jump_m + max_vertical_speed_m_s Δt from the last accepted reading,
  /// which at 50 Hz (16 cm) let a 15 cm box on the floor pass as a descent.
  std::optional<AltitudeObservation> add(const RangeSample& s, double roll, double pitch, Verdict* verdict = nullptr,
                                         const std::optional<AltitudeObservation>& predicted = std::nullopt);

  /// Forget the history (a new start of the auxiliary estimator); the ground offset is kept.
  void restart();
  /// Height of the current ground above the first ground seen [m] (sum of accepted floor steps).
  double groundOffset() const { return ground_offset_; }

 private:
  RangeAltitudeOptions options_;
  Pose T_ir_;
  double max_range_m_;
  double noise_std_m_;
  std::optional<double> last_z_;  // last accepted raw altitude (before the ground offset)
  Timestamp last_t_ns_ = 0;
  std::optional<double> filtered_;
  int jumped_ = 0;         // consecutive consistent jumped readings
  double jumped_z_ = 0.0;  // the newest of them
  Timestamp jumped_t_ns_ = 0;
  double jumped_sum_ = 0.0;             // sum of the jumped readings
  std::optional<double> jumped_pred_;   // the filter's (raw) prediction at the first of them
  double ground_offset_ = 0.0;
};

const char* toString(RangeAltitude::Verdict v);

}  // namespace msvio
