#pragma once
/// @file Stillness from the IMU alone: the rest test of the range-less rest mode (docs/aux.md,
/// "Rest without a rangefinder"). Not in the thesis, whose rest detection (4.4.1) needs the
/// rangefinder.
///
/// Over a window of the last T seconds of samples (â, ω̂), three statistics, each a vector mean
/// difference normalized by what white noise of density σ (the configured IMU noise, σ_a and σ_ω)
/// gives that difference:
///   reference: z_ref = |mean_T − ref| / (σ √(2/T)), ref the mean of the rest's first window T
///              (while it fills: the samples since the rest began); tested at rest only;
///   halves:    z_half = |mean(newest T/2) − mean(oldest T/2)| / (2σ/√T), at rest and to enter it;
///   bias:      z_bias = |mean_T(ω̂) − b_ω| / (σ_ω √(2/T)), b_ω the gyro reference of the last
///              rest; tested to enter a rest again (a steady rotation passes the halves test).
/// Still iff every z < threshold_sigmas and ||mean_T(â)| − g| < gravity_tolerance_m_s2.
/// Vibration (rotor lines, ground contact) averages out of the means; it is not white, so σ
/// should be the in-flight noise density (config/euroc_mono.yaml sets the measured one). An IMU
/// cannot tell rest from a constant velocity, nor (briefly) a constant horizontal acceleration
/// from a tilt: the test sees changes of the specific force and rotation only.

#include <Eigen/Core>
#include <deque>
#include <optional>
#include <string>

#include "msvio/core/measurements.h"
#include "msvio/core/params.h"

namespace msvio {

struct StillnessOptions {
  /// T: the window of the means [s].
  double window_s = 1.0;
  /// Bound on each normalized statistic [σ of white noise]. 9: the static EuRoC clip (motors
  /// spinning up on the ground) reaches 6.1 (halves, gyro) and 2.2 (reference) with the measured
  /// in-flight densities of config/euroc_mono.yaml, T = 1 s.
  double threshold_sigmas = 9.0;
  /// ||mean â| − g| below this [m/s²]: an accelerometer bias / scale error allowance (the
  /// ADIS16448 of the static clip: 0.057 m/s² at most over 1 s windows).
  double gravity_tolerance_m_s2 = 0.3;

  template <class V>
  void visitFields(V& v) {
    v("window_s", window_s, "[s] window of the IMU stillness test", Constraint::range(0.02, 60.0));
    v("threshold_sigmas", threshold_sigmas,
      "[-] stillness: bound on the window-mean differences, in sigmas of the configured IMU white noise",
      Constraint::positive());
    v("gravity_tolerance_m_s2", gravity_tolerance_m_s2, "[m/s^2] stillness: ||mean acc| - g| below this",
      Constraint::positive());
  }
};

/// The statistics of the last test (for events and tests).
struct StillnessTest {
  bool still = false;
  double z_ref_acc = 0.0, z_ref_gyro = 0.0;    ///< reference statistics (at rest) [σ]
  double z_half_acc = 0.0, z_half_gyro = 0.0;  ///< halves statistics [σ]
  double z_bias = 0.0;                         ///< gyro against the last rest's reference [σ]
  double gravity_dev_m_s2 = 0.0;               ///< |mean â| − g [m/s²]
  /// The first statistic over its bound ("" when still), e.g. "accelerometer halves 12.3 sigma".
  std::string why;
};

class StillnessDetector {
 public:
  /// sigma_acc, sigma_gyro: white-noise densities [m/s²/√Hz], [rad/s/√Hz]; gravity [m/s²].
  StillnessDetector(const StillnessOptions& options, double sigma_acc, double sigma_gyro, double gravity);

  void add(const ImuSample& s);
  /// A rest begins now: its reference is collected from here.
  void beginRest();
  /// The rest ended (its gyro reference stays, for the bias statistic).
  void endRest();
  bool inRest() const { return in_rest_; }
  /// The test on the current window: at rest, reference and halves; else halves and bias (false
  /// before a full window out of rest).
  StillnessTest test() const;
  /// The rest's reference means (valid once a sample arrived in the rest).
  Eigen::Vector3d referenceAcc() const;
  Eigen::Vector3d referenceGyro() const;
  /// Bounds in physical units: reference-statistic threshold of the accelerometer [m/s²] and gyro [rad/s].
  double accBound() const;
  double gyroBound() const;

 private:
  StillnessOptions options_;
  double sigma_a_, sigma_w_, g_;
  std::deque<ImuSample> window_;
  bool in_rest_ = false;
  // Reference accumulation of the current rest: sums over its first window_s.
  Eigen::Vector3d ref_acc_sum_ = Eigen::Vector3d::Zero(), ref_gyro_sum_ = Eigen::Vector3d::Zero();
  int ref_n_ = 0;
  Timestamp ref_t0_ = 0;
  bool ref_full_ = false;
  std::optional<Eigen::Vector3d> last_gyro_ref_;
};

}  // namespace msvio
