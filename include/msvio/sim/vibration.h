#pragma once
/// @file Band-limited IMU vibration (multirotor-like): rotor-harmonic lines with a slowly drifting
/// rotor frequency plus band-pass-filtered Gaussian noise, added to the true specific force and
/// angular rate before the sensor's scale/misalignment (sim/imu_sim.h; docs/sim.md, "Vibration").
///
/// Per axis j of each sensor (accelerometer, gyroscope), with total RMS r_j:
///   v_j(t) = Σ_k A_jk sin(k θ(t) + φ_jk) + n_j(t)
///   θ(t)   = 2π f0 t + Δf T (cos ψ − cos(2π t / T + ψ))   (rotor frequency f0 + Δf sin(2π t/T + ψ))
/// The lines k = 1..K (only those with k (f0 + Δf) <= band_high_hz) carry the share h =
/// harmonic_fraction of the variance r_j², split ∝ 1/k² (A_jk² / 2 = h r_j² w_k, Σ w_k = 1); the rest,
/// (1 − h) r_j², is Gaussian white noise through a 4th-order Butterworth high-pass at band_low_hz
/// and a 4th-order Butterworth low-pass at band_high_hz. Both are continuous-time signals: the
/// noise runs at an internal rate M · rate_hz with M >= 4 band_high_hz / rate_hz, and the IMU
/// takes every M-th value without an anti-alias filter, so content above rate_hz / 2 folds back as
/// it does in a real MEMS IMU sampled below its vibration band. ψ and φ_jk are uniform random,
/// the rotor is shared by the two sensors (one frame), every axis has its own phases and noise.
/// Deterministic for a seed (sim/random.h).

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "msvio/core/params.h"
#include "msvio/core/status.h"
#include "msvio/sim/random.h"

namespace msvio::sim {

struct VibrationOptions {
  Eigen::Vector3d acc_rms = Eigen::Vector3d::Zero();   ///< total RMS per accelerometer axis [m/s^2]
  Eigen::Vector3d gyro_rms = Eigen::Vector3d::Zero();  ///< total RMS per gyroscope axis [rad/s]
  double band_low_hz = 60.0;    ///< lower edge of the vibration band (continuous time) [Hz]
  double band_high_hz = 200.0;  ///< upper edge [Hz]; may exceed rate_hz / 2 (aliases)
  double rotor_freq_hz = 80.0;  ///< mean rotor (fundamental) frequency f0 [Hz]
  double rotor_drift_hz = 0.0;  ///< amplitude Δf of the slow sinusoidal rotor-frequency drift [Hz]
  double rotor_drift_period_s = 10.0;  ///< period T of that drift [s]
  int harmonics = 3;                   ///< K: rotor harmonics 1..K (those inside the band)
  double harmonic_fraction = 0.5;      ///< h: share of the variance in the rotor lines [-]

  template <class V>
  void visitFields(V& v) {
    // Bounds: 50 m/s^2 and 5 rad/s RMS are far beyond a mounted MEMS IMU (a real ADIS16448 on a
    // MAV: ~1 m/s^2 and 0.04 rad/s above 20 Hz, docs/sim.md); 20 kHz covers any rotor or gear.
    v("acc_rms", acc_rms, "[m/s^2] vibration RMS per accelerometer axis (0: none)",
      Constraint::range(0.0, 50.0));
    v("gyro_rms", gyro_rms, "[rad/s] vibration RMS per gyroscope axis (0: none)",
      Constraint::range(0.0, 5.0));
    v("band_low_hz", band_low_hz, "[Hz] lower band edge (continuous time)", Constraint::range(1.0, 20000.0));
    v("band_high_hz", band_high_hz, "[Hz] upper band edge (may exceed the IMU's Nyquist rate: aliases)",
      Constraint::range(1.0, 20000.0));
    v("rotor_freq_hz", rotor_freq_hz, "[Hz] mean rotor frequency (fundamental line)",
      Constraint::range(1.0, 20000.0));
    v("rotor_drift_hz", rotor_drift_hz, "[Hz] amplitude of the slow rotor-frequency drift",
      Constraint::nonNegative());
    v("rotor_drift_period_s", rotor_drift_period_s, "[s] period of the rotor-frequency drift",
      Constraint::range(1e-3, 1e6));
    v("harmonics", harmonics, "[-] rotor harmonics 1..K (those below band_high_hz)",
      Constraint::range(1, 16));
    v("harmonic_fraction", harmonic_fraction, "[-] share of the vibration variance in the rotor lines",
      Constraint::range(0.0, 1.0));
  }
  /// band_low < band_high; with rotor lines, the fundamental's whole drift range inside the band.
  Status validate() const;
  /// True when the options add anything (some RMS > 0).
  bool enabled() const { return acc_rms.maxCoeff() > 0.0 || gyro_rms.maxCoeff() > 0.0; }
};

/// Streams the vibration of VibrationOptions at an IMU's sample instants t_k = k / rate_hz.
class VibrationModel {
 public:
  /// `rate_hz`: the IMU's sample rate. The options must be valid (validateOptions).
  VibrationModel(const VibrationOptions& opts, double rate_hz, uint64_t seed);

  /// Vibration at the next sample (k = 0, 1, ...): `t_s` is that sample's time since the first
  /// one [s] (the rotor lines use it; the noise advances one IMU period per call).
  void next(double t_s, Eigen::Vector3d* acc, Eigen::Vector3d* gyro);

  /// The internal noise rate factor M (>= 1).
  int oversampling() const { return m_; }
  /// Frequencies k f0 of the rotor lines that are generated (without drift) [Hz].
  std::vector<double> lineFrequencies() const;

 private:
  /// Transposed direct-form-II biquad, coefficients normalized by a0.
  struct Biquad {
    double b0 = 1, b1 = 0, b2 = 0, a1 = 0, a2 = 0;
    double s1 = 0, s2 = 0;
    double step(double x) {
      const double y = b0 * x + s1;
      s1 = b1 * x - a1 * y + s2;
      s2 = b2 * x - a2 * y;
      return y;
    }
  };
  /// One noise channel: its generator, the band-pass cascade and the input scale.
  struct NoiseChannel {
    Rng rng{0};
    std::vector<Biquad> filter;
    double sigma_in = 0.0;
    double step() {
      double x = sigma_in * rng.normal();
      for (Biquad& b : filter) x = b.step(x);
      return x;
    }
  };
  /// One sensor axis: line amplitudes and phases, plus noise (when its variance share is > 0).
  struct Axis {
    std::vector<double> amp, phase;
    bool has_noise = false;
    NoiseChannel noise;
  };

  std::vector<Biquad> bandPass(double fs) const;

  VibrationOptions o_;
  int m_ = 1;
  double drift_phase_ = 0.0;
  std::vector<Axis> axes_;  ///< acc x, y, z, gyro x, y, z
};

}  // namespace msvio::sim
