// Band-limited IMU vibration (sim/vibration.h): RMS as configured, power inside the band,
// aliasing like a sampled signal, deterministic per seed, and zero RMS leaves simulateImu's
// samples bit-identical.
#include <cmath>
#include <complex>
#include <vector>

#include <gtest/gtest.h>

#include "msvio/sim/imu_sim.h"
#include "msvio/sim/vibration.h"

namespace msvio::sim {
namespace {

/// The preset's vibration (scenarios/euroc_room_realistic.yaml) with different RMS per axis.
VibrationOptions rotorLike() {
  VibrationOptions o;
  o.acc_rms = Eigen::Vector3d(0.11, 0.05, 0.3);
  o.gyro_rms = Eigen::Vector3d(0.005, 0.02, 0.001);
  o.band_low_hz = 60;
  o.band_high_hz = 240;
  o.rotor_freq_hz = 113;
  o.rotor_drift_hz = 3;
  o.rotor_drift_period_s = 7;
  o.harmonics = 2;
  o.harmonic_fraction = 0.5;
  return o;
}

/// n samples of the 6 channels (acc xyz, gyro xyz) at `rate_hz`.
std::vector<std::vector<double>> generate(const VibrationOptions& o, double rate_hz, int n, uint64_t seed) {
  EXPECT_TRUE(validateOptions(o).ok()) << validateOptions(o).message();
  VibrationModel m(o, rate_hz, seed);
  std::vector<std::vector<double>> ch(6, std::vector<double>(static_cast<size_t>(n)));
  for (int k = 0; k < n; ++k) {
    Eigen::Vector3d a, g;
    m.next(k / rate_hz, &a, &g);
    for (int j = 0; j < 3; ++j) {
      ch[static_cast<size_t>(j)][static_cast<size_t>(k)] = a[j];
      ch[static_cast<size_t>(j) + 3][static_cast<size_t>(k)] = g[j];
    }
  }
  return ch;
}

double rms(const std::vector<double>& x) {
  double s = 0;
  for (double v : x) s += v * v;
  return std::sqrt(s / static_cast<double>(x.size()));
}

/// One-sided power per DFT bin 0..N/2 (plain DFT with a twiddle table, Hann window).
std::vector<double> powerSpectrum(const std::vector<double>& x) {
  const size_t n = x.size();
  std::vector<std::complex<double>> tw(n);
  for (size_t i = 0; i < n; ++i) {
    tw[i] = std::polar(1.0, -2.0 * M_PI * static_cast<double>(i) / static_cast<double>(n));
  }
  std::vector<double> xw(n);
  for (size_t i = 0; i < n; ++i) {
    xw[i] = x[i] * (0.5 - 0.5 * std::cos(2.0 * M_PI * static_cast<double>(i) / static_cast<double>(n)));
  }
  std::vector<double> p(n / 2 + 1);
  for (size_t k = 0; k <= n / 2; ++k) {
    std::complex<double> s = 0;
    for (size_t i = 0; i < n; ++i) s += xw[i] * tw[(k * i) % n];
    p[k] = std::norm(s);
  }
  return p;
}

TEST(Vibration, RmsPerAxisMatchesTheOptionAliasedOrNot) {
  const VibrationOptions o = rotorLike();
  for (double rate : {200.0, 1000.0}) {  // 200 Hz: the band folds around 100 Hz
    const auto ch = generate(o, rate, static_cast<int>(60 * rate), 7);
    for (int j = 0; j < 6; ++j) {
      const double want = j < 3 ? o.acc_rms[j] : o.gyro_rms[j - 3];
      const double got = rms(ch[static_cast<size_t>(j)]);
      EXPECT_NEAR(got / want, 1.0, 0.03) << "rate " << rate << " channel " << j;
      double mean = 0;
      for (double v : ch[static_cast<size_t>(j)]) mean += v;
      EXPECT_LT(std::abs(mean / ch[0].size()), 0.02 * want) << j;  // zero mean: no bias
    }
  }
  // Lines only and noise only also have the configured RMS (the split is by variance).
  for (double h : {0.0, 1.0}) {
    VibrationOptions p = rotorLike();
    p.harmonic_fraction = h;
    const auto ch = generate(p, 200, 12000, 3);
    EXPECT_NEAR(rms(ch[0]) / p.acc_rms[0], 1.0, 0.03) << "harmonic_fraction " << h;
  }
}

TEST(Vibration, SpectrumIsInsideTheBand) {
  // Sampled fast enough not to alias: 1 kHz, band 60-200 Hz, rotor 80 +- 2 Hz (lines 80, 160 Hz;
  // the 3rd at 240 Hz is above the band and left out).
  VibrationOptions o = rotorLike();
  o.band_low_hz = 60;
  o.band_high_hz = 200;
  o.rotor_freq_hz = 80;
  o.rotor_drift_hz = 2;
  o.harmonics = 3;
  o.acc_rms = Eigen::Vector3d(0.1, 0.1, 0.1);
  VibrationModel probe(o, 1000, 1);
  ASSERT_EQ(probe.lineFrequencies(), (std::vector<double>{80, 160}));
  const double rate = 1000;
  const size_t n = 4096;
  const auto ch = generate(o, rate, static_cast<int>(n), 11);
  const std::vector<double> p = powerSpectrum(ch[0]);
  double total = 0, inside = 0, far_below = 0, far_above = 0;
  for (size_t k = 1; k < p.size(); ++k) {
    const double f = k * rate / n;
    total += p[k];
    if (f >= 50 && f <= 240) inside += p[k];
    if (f < 30) far_below += p[k];
    if (f > 320) far_above += p[k];
  }
  std::printf("power inside [50, 240] Hz: %.4f, below 30 Hz: %.2g, above 320 Hz: %.2g\n", inside / total,
              far_below / total, far_above / total);
  // 4th-order Butterworth skirts: measured 0.986 inside, 4.3e-5 below 30 Hz, 1.4e-4 above 320 Hz
  // (white noise would put 38 % outside [50, 240] Hz); bounds ~1.5x the measured leakage.
  EXPECT_GT(inside / total, 0.979);
  EXPECT_LT(far_below / total, 7e-5);
  EXPECT_LT(far_above / total, 2.1e-4);
}

TEST(Vibration, LineAboveNyquistAliasesLikeASampledSignal) {
  // A 113 Hz rotor line sampled at 200 Hz appears at 200 - 113 = 87 Hz.
  VibrationOptions o = rotorLike();
  o.rotor_drift_hz = 0;
  o.harmonics = 1;
  o.harmonic_fraction = 1.0;
  const size_t n = 2000;
  const auto ch = generate(o, 200, static_cast<int>(n), 5);
  const std::vector<double> p = powerSpectrum(ch[0]);
  size_t peak = 1;
  for (size_t k = 1; k < p.size(); ++k) {
    if (p[k] > p[peak]) peak = k;
  }
  EXPECT_NEAR(peak * 200.0 / n, 87.0, 0.2);
}

TEST(Vibration, DeterministicPerSeed) {
  const VibrationOptions o = rotorLike();
  const auto a = generate(o, 200, 500, 1), b = generate(o, 200, 500, 1), c = generate(o, 200, 500, 2);
  EXPECT_EQ(a, b);
  EXPECT_NE(a[0], c[0]);
}

TEST(Vibration, ZeroRmsLeavesImuSamplesBitIdenticalAndAddsNothingElse) {
  const auto traj = makeLissajousTrajectory({0, 0, 1.2}, {1.5, 1.5, 0.4}, 0.1, 5, 1.0, 0.15);
  ImuSimOptions plain;
  plain.initial_acc_bias = Eigen::Vector3d(0.1, -0.05, 0.08);
  ImuSimOptions zero = plain;  // every vibration option changed except the amplitudes
  zero.vibration = rotorLike();
  zero.vibration.acc_rms.setZero();
  zero.vibration.gyro_rms.setZero();
  ASSERT_TRUE(validateOptions(zero).ok());
  const auto s0 = simulateImu(*traj, plain, 0, 5 * kNsPerSec, 4);
  const auto s1 = simulateImu(*traj, zero, 0, 5 * kNsPerSec, 4);
  ASSERT_EQ(s0.size(), s1.size());
  for (size_t k = 0; k < s0.size(); ++k) {
    ASSERT_EQ(s0[k].meas.t_ns, s1[k].meas.t_ns);
    for (int j = 0; j < 3; ++j) {
      ASSERT_EQ(s0[k].meas.acc[j], s1[k].meas.acc[j]) << k;
      ASSERT_EQ(s0[k].meas.gyro[j], s1[k].meas.gyro[j]) << k;
    }
  }
  // Accelerometer vibration only: the gyro samples and the true biases keep their values (the
  // vibration has random streams of its own), the accelerometer moves by the vibration.
  ImuSimOptions acc_only = plain;
  acc_only.vibration = rotorLike();
  acc_only.vibration.gyro_rms.setZero();
  const auto s2 = simulateImu(*traj, acc_only, 0, 5 * kNsPerSec, 4);
  double d2 = 0;
  for (size_t k = 0; k < s0.size(); ++k) {
    ASSERT_EQ(s0[k].meas.gyro, s2[k].meas.gyro) << k;
    ASSERT_EQ(s0[k].acc_bias, s2[k].acc_bias) << k;
    d2 += (s2[k].meas.acc - s0[k].meas.acc).squaredNorm();
  }
  const double want = acc_only.vibration.acc_rms.norm();  // sqrt of the summed per-axis variances
  EXPECT_NEAR(std::sqrt(d2 / s0.size()) / want, 1.0, 0.05);
}

TEST(Vibration, OptionsAreValidated) {
  VibrationOptions o = rotorLike();
  EXPECT_TRUE(validateOptions(o).ok());
  o.band_low_hz = 300;  // above band_high_hz
  EXPECT_FALSE(validateOptions(o).ok());
  o = rotorLike();
  o.rotor_freq_hz = 250;  // fundamental outside the band
  EXPECT_NE(validateOptions(o).message().find("rotor"), std::string::npos) << validateOptions(o).message();
  o.harmonic_fraction = 0;  // no lines: the rotor frequency does not matter
  EXPECT_TRUE(validateOptions(o).ok());
  o.acc_rms = Eigen::Vector3d(0, 100, 0);
  EXPECT_NE(validateOptions(o).message().find("acc_rms"), std::string::npos);
}

}  // namespace
}  // namespace msvio::sim
