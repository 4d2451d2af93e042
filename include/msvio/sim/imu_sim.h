#pragma once
/// @file IMU simulation from a twice-differentiable trajectory (thesis 3.2.1, eq. 3.6-3.10).
///
/// Measurement model (3.6)-(3.7) with L_a = (diag(s_a) M_a)^-1, L_ω = (diag(s_ω) M_ω)^-1 (3.8-3.9):
///   â = L_a^-1 f_i + b_a + n_a,   f_i = R_bi^T (R_wb^T (a_w − g_w) + α_b × p_bi + ω_b × (ω_b × p_bi))
///   ω̂ = L_ω^-1 ω_i + b_ω + n_ω,   ω_i = R_bi^T ω_b
/// where (R_bi, p_bi) is the IMU pose in the body frame (identity by default: IMU = body).
/// Discrete noise (EuRoC/Kalibr convention): white noise σ_d = density / sqrt(Δt) per sample,
/// bias random walk b_{k+1} = b_k + rw · sqrt(Δt) · ξ, ξ ~ N(0, I).
/// Optional band-limited vibration v_a, v_ω (sim/vibration.h) is added to f_i and ω_i before L^-1:
/// it is motion of the sensor (µm, µrad amplitudes at these frequencies), not of the body, so the
/// ground truth does not contain it.
/// Defaults: EuRoC's ADIS16448 values (../shared/data/euroc_v101_static/mav0/imu0/sensor.yaml).

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "msvio/core/measurements.h"
#include "msvio/core/params.h"
#include "msvio/sensors/calibration.h"
#include "msvio/sim/trajectory.h"
#include "msvio/sim/vibration.h"

namespace msvio::sim {

/// Noise values imu0/sensor.yaml states when they should differ from the simulated ones (a
/// datasheet value next to a worse true sensor, or an inflated value as Kalibr users write);
/// 0 = the simulated value. The simulated values go to imu0/sensor_truth.yaml.
struct ImuNominalNoise {
  double gyro_noise_density = 0.0;  ///< [rad/s/sqrt(Hz)]
  double gyro_random_walk = 0.0;    ///< [rad/s^2/sqrt(Hz)]
  double acc_noise_density = 0.0;   ///< [m/s^2/sqrt(Hz)]
  double acc_random_walk = 0.0;     ///< [m/s^3/sqrt(Hz)]

  template <class V>
  void visitFields(V& v) {
    // Same bounds as the simulated values (ImuSimOptions).
    v("gyro_noise_density", gyro_noise_density, "[rad/s/sqrt(Hz)] stated gyro white noise (0: simulated)",
      Constraint::range(0.0, 1.0));
    v("gyro_random_walk", gyro_random_walk, "[rad/s^2/sqrt(Hz)] stated gyro bias walk (0: simulated)",
      Constraint::range(0.0, 1.0));
    v("acc_noise_density", acc_noise_density, "[m/s^2/sqrt(Hz)] stated accel white noise (0: simulated)",
      Constraint::range(0.0, 1.0));
    v("acc_random_walk", acc_random_walk, "[m/s^3/sqrt(Hz)] stated accel bias walk (0: simulated)",
      Constraint::range(0.0, 1.0));
  }
};

struct ImuSimOptions {
  double rate_hz = 200.0;                      ///< [Hz]
  double gyro_noise_density = DefaultImuNoise::kGyroNoiseDensity;  ///< [rad/s/sqrt(Hz)]
  double gyro_random_walk = DefaultImuNoise::kGyroRandomWalk;      ///< [rad/s^2/sqrt(Hz)]
  double acc_noise_density = DefaultImuNoise::kAccNoiseDensity;    ///< [m/s^2/sqrt(Hz)]
  double acc_random_walk = DefaultImuNoise::kAccRandomWalk;        ///< [m/s^3/sqrt(Hz)]
  bool noise = true;                           ///< false: exact (noise- and drift-free) samples
  Eigen::Vector3d initial_gyro_bias = Eigen::Vector3d::Zero();  ///< [rad/s]
  Eigen::Vector3d initial_acc_bias = Eigen::Vector3d::Zero();   ///< [m/s^2]
  Eigen::Matrix3d L_a = Eigen::Matrix3d::Identity();  ///< accel scale/misalignment (3.8), lower triangular
  Eigen::Matrix3d L_w = Eigen::Matrix3d::Identity();  ///< gyro scale/misalignment (3.9), full
  Eigen::Vector3d p_bi = Eigen::Vector3d::Zero();     ///< IMU position in the body frame [m]
  Eigen::Vector3d rpy_bi = Eigen::Vector3d::Zero();   ///< IMU orientation in body, ZYX roll/pitch/yaw [rad]
  /// Optional EuRoC/ASL imu0/data.csv whose samples are copied instead of simulated
  /// (sim/recorded_imu.h); the noise, bias, rate and L options then only describe the sensor in
  /// sensor.yaml (its rate_hz is the file's). Relative paths: see loadScenario().
  std::string recorded;
  VibrationOptions vibration;  ///< band-limited vibration (zero RMS: none, output unchanged)
  /// Ground contact: this vibration is added on top while the body stands on the ground — its
  /// z at or below ground_contact_z_m (a landed multirotor with its rotors turning shakes on its
  /// gear: the static EuRoC clip's ADIS16448 sees 0.45 m/s² and 0.04 rad/s per sample there, at
  /// ~70 Hz and 17-19 Hz). Zero RMS: none (output unchanged).
  VibrationOptions ground_vibration;
  double ground_contact_z_m = 0.0;  ///< [m] world z of the body at and below which it touches the ground
  ImuNominalNoise nominal_noise;  ///< what sensor.yaml states (0: the simulated values)

  template <class V>
  void visitFields(V& v) {
    // Bounds (docs/sim.md, "Limits"): stamps are integer ns, t_k = k * round(1e9 / rate), so the
    // rate must leave a period of many ns; 10 kHz is beyond any VIO IMU (100 Hz - 1 kHz) and
    // keeps the period >= 100000 ns. Noise: 1 in SI units is over 100x the worst MEMS
    // datasheet (EuRoC's ADIS16448: 1.7e-4, 1.9e-5, 2e-3, 3e-3); larger values are typos.
    v("rate_hz", rate_hz, "[Hz] IMU sample rate", Constraint::range(1.0, 10000.0));
    v("gyro_noise_density", gyro_noise_density, "[rad/s/sqrt(Hz)] gyro white noise",
      Constraint::range(0.0, 1.0));
    v("gyro_random_walk", gyro_random_walk, "[rad/s^2/sqrt(Hz)] gyro bias random walk",
      Constraint::range(0.0, 1.0));
    v("acc_noise_density", acc_noise_density, "[m/s^2/sqrt(Hz)] accelerometer white noise",
      Constraint::range(0.0, 1.0));
    v("acc_random_walk", acc_random_walk, "[m/s^3/sqrt(Hz)] accelerometer bias random walk",
      Constraint::range(0.0, 1.0));
    v("noise", noise, "[bool] add white noise and bias random walk");
    v("initial_gyro_bias", initial_gyro_bias, "[rad/s] gyro bias at the first sample");
    v("initial_acc_bias", initial_acc_bias, "[m/s^2] accelerometer bias at the first sample");
    v("L_a", L_a, "[-] accelerometer scale/misalignment L_a (thesis 3.8, lower triangular)");
    v("L_w", L_w, "[-] gyroscope scale/misalignment L_w (thesis 3.9)");
    v("p_bi", p_bi, "[m] IMU position in the body frame");
    v("rpy_bi", rpy_bi, "[rad] IMU orientation in the body frame (roll, pitch, yaw; ZYX)");
    v("recorded", recorded, "[path] EuRoC/ASL imu0 data.csv to copy instead of simulating the IMU");
    v.section("vibration", vibration, "band-limited vibration (rotor lines + band-pass noise)");
    v.section("ground_vibration", ground_vibration,
              "vibration added while the body stands on the ground (z <= ground_contact_z_m)");
    v("ground_contact_z_m", ground_contact_z_m, "[m] body z at and below which it touches the ground");
    v.section("nominal_noise", nominal_noise, "noise values imu0/sensor.yaml states (0: the simulated ones)");
  }
  Status validate() const;

  /// The EuRoC sensor.yaml view of these options: the nominal noise values (nominal_noise where
  /// set, else the simulated ones).
  ImuCalibration calibration() const;
  /// The same with the simulated (true) noise values (imu0/sensor_truth.yaml).
  ImuCalibration trueCalibration() const;
};

/// One simulated sample with its truth.
struct ImuSimSample {
  ImuSample meas;                                   ///< what the IMU reports (IMU frame)
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();  ///< true b_ω at this sample [rad/s]
  Eigen::Vector3d acc_bias = Eigen::Vector3d::Zero();   ///< true b_a at this sample [m/s^2]
  KinematicState truth;                             ///< body state at the sample time
};

/// Simulates IMU samples at t_k = t0_ns + k·round(1e9/rate_hz) for t_k <= t1_ns.
/// Deterministic for a given seed (sim/random.h).
std::vector<ImuSimSample> simulateImu(const SimTrajectory& traj, const ImuSimOptions& opts,
                                      Timestamp t0_ns, Timestamp t1_ns, uint64_t seed);

/// Noise-free specific force and angular velocity at the IMU (the bracketed terms above,
/// before L^-1, bias and noise).
void idealImu(const KinematicState& s, const ImuSimOptions& opts, Eigen::Vector3d* f_i,
              Eigen::Vector3d* omega_i);

}  // namespace msvio::sim
