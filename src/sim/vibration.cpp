#include "msvio/sim/vibration.h"

#include <algorithm>
#include <cmath>

namespace msvio::sim {
namespace {

/// Q of the two second-order sections of a 4th-order Butterworth filter:
/// Q_k = 1 / (2 cos((2k − 1) π / 8)), k = 1, 2.
constexpr double kButterworthQ4[2] = {0.54119610014619698, 1.3065629648763766};

}  // namespace

Status VibrationOptions::validate() const {
  if (!(band_low_hz < band_high_hz)) {
    return Status::Errorf("band_low_hz ({}) must be below band_high_hz ({})", band_low_hz, band_high_hz);
  }
  if (harmonic_fraction > 0.0 &&
      (rotor_freq_hz - rotor_drift_hz < band_low_hz || rotor_freq_hz + rotor_drift_hz > band_high_hz)) {
    return Status::Errorf(
        "the rotor fundamental rotor_freq_hz +- rotor_drift_hz = {} +- {} Hz must lie inside the band "
        "[{}, {}] Hz (or set harmonic_fraction: 0)",
        rotor_freq_hz, rotor_drift_hz, band_low_hz, band_high_hz);
  }
  return Status::Ok();
}

std::vector<double> VibrationModel::lineFrequencies() const {
  std::vector<double> f;
  if (o_.harmonic_fraction <= 0.0) return f;
  for (int k = 1; k <= o_.harmonics; ++k) {
    // The whole drift range of a line must stay below the band's upper edge.
    if (k * (o_.rotor_freq_hz + o_.rotor_drift_hz) > o_.band_high_hz) break;
    f.push_back(k * o_.rotor_freq_hz);
  }
  return f;
}

std::vector<VibrationModel::Biquad> VibrationModel::bandPass(double fs) const {
  // Bilinear-transform biquads (RBJ audio-EQ cookbook forms, cutoff pre-warped exactly):
  // two high-pass sections at band_low, two low-pass sections at band_high.
  std::vector<Biquad> out;
  for (int lowpass = 0; lowpass < 2; ++lowpass) {
    const double f = lowpass ? o_.band_high_hz : o_.band_low_hz;
    const double w0 = 2.0 * M_PI * f / fs;
    const double c = std::cos(w0);
    for (double q : kButterworthQ4) {
      const double alpha = std::sin(w0) / (2.0 * q);
      const double a0 = 1.0 + alpha;
      Biquad b;
      if (lowpass) {
        b.b0 = 0.5 * (1.0 - c) / a0;
        b.b1 = (1.0 - c) / a0;
      } else {
        b.b0 = 0.5 * (1.0 + c) / a0;
        b.b1 = -(1.0 + c) / a0;
      }
      b.b2 = b.b0;
      b.a1 = -2.0 * c / a0;
      b.a2 = (1.0 - alpha) / a0;
      out.push_back(b);
    }
  }
  return out;
}

VibrationModel::VibrationModel(const VibrationOptions& opts, double rate_hz, uint64_t seed) : o_(opts) {
  // Internal noise rate: band_high at most 1/4 of it, so the low-pass edge is well resolved.
  m_ = std::max(1, static_cast<int>(std::ceil(4.0 * o_.band_high_hz / rate_hz - 1e-9)));
  const double fs = m_ * rate_hz;
  const std::vector<double> lines = lineFrequencies();
  std::vector<double> w(lines.size());
  double wsum = 0.0;
  for (size_t k = 0; k < lines.size(); ++k) wsum += (w[k] = 1.0 / ((k + 1.0) * (k + 1.0)));
  const double h = lines.empty() ? 0.0 : o_.harmonic_fraction;

  // Noise gain Σ g_n² of the cascade from its impulse response, run until the slowest section
  // (the high-pass at band_low, Q 1.31: time constant Q / (π band_low)) has decayed by ~e^-120.
  std::vector<Biquad> proto = bandPass(fs);
  const long long n_imp = 1000 + static_cast<long long>(std::ceil(50.0 * fs / o_.band_low_hz));
  double gain2 = 0.0;
  {
    std::vector<Biquad> f = proto;
    for (long long n = 0; n < n_imp; ++n) {
      double x = n == 0 ? 1.0 : 0.0;
      for (Biquad& b : f) x = b.step(x);
      gain2 += x * x;
    }
  }

  // Draw order fixed (drift phase, then per axis the line phases) for reproducibility.
  Rng rng(mixSeed(seed ^ 0x5EB1B0A7ULL));
  drift_phase_ = rng.uniform(0.0, 2.0 * M_PI);
  axes_.resize(6);
  for (int j = 0; j < 6; ++j) {
    const double r = j < 3 ? o_.acc_rms[j] : o_.gyro_rms[j - 3];
    Axis& a = axes_[static_cast<size_t>(j)];
    for (size_t k = 0; k < lines.size(); ++k) {
      a.amp.push_back(std::sqrt(2.0 * h * w[k] / wsum) * r);
      a.phase.push_back(rng.uniform(0.0, 2.0 * M_PI));
    }
    const double noise_var = (1.0 - h) * r * r;
    if (noise_var > 0.0) {
      a.has_noise = true;
      a.noise.rng = Rng(mixSeed(seed ^ (0x0B5E77ULL + 0x9E37ULL * static_cast<uint64_t>(j))));
      a.noise.filter = proto;
      a.noise.sigma_in = std::sqrt(noise_var / gain2);
      // Burn-in: start in the stationary state, not from rest.
      for (long long n = 0; n < n_imp; ++n) (void)a.noise.step();
    }
  }
}

void VibrationModel::next(double t_s, Eigen::Vector3d* acc, Eigen::Vector3d* gyro) {
  const double T = o_.rotor_drift_period_s;
  const double theta =
      2.0 * M_PI * o_.rotor_freq_hz * t_s +
      o_.rotor_drift_hz * T * (std::cos(drift_phase_) - std::cos(2.0 * M_PI * t_s / T + drift_phase_));
  for (int j = 0; j < 6; ++j) {
    Axis& a = axes_[static_cast<size_t>(j)];
    double v = 0.0;
    for (size_t k = 0; k < a.amp.size(); ++k) v += a.amp[k] * std::sin((k + 1.0) * theta + a.phase[k]);
    if (a.has_noise) {
      // M internal steps per IMU period; the IMU sees every M-th value (no anti-alias filter).
      for (int i = 1; i < m_; ++i) (void)a.noise.step();
      v += a.noise.step();
    }
    (j < 3 ? (*acc)[j] : (*gyro)[j - 3]) = v;
  }
}

}  // namespace msvio::sim
