#pragma once
/// @file IMU noise model, intrinsics and preintegration/propagation parameters (thesis 3.2.1),
/// and the measurement model (3.6-3.12).
///
/// Measurement model (3.6)-(3.7), rewritten with the combined scale/misalignment matrices
/// L_a = (diag(s_a) M_a)^-1 (lower triangular) and L_ω = (diag(s_ω) M_ω)^-1 (full), (3.8)-(3.10):
///   a_w = R_wb L_a (â_b − b_a − n_a) + g_w        (3.11)
///   ω_b = L_ω (ω̂_b − b_ω − n_ω)                   (3.12)
/// Identity intrinsics model an ideal IMU.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "msvio/core/params.h"
#include "msvio/core/status.h"
#include "msvio/sensors/calibration.h"
#include "msvio/sensors/imu_intrinsics.h"

namespace msvio {

/// Which of ImuOptions' four noise values a configuration file set explicitly. The estimator
/// takes the IMU noise from the rig (the dataset's imu0/sensor.yaml, else the defaults) except
/// for the values marked here, which the user's configuration overrides (docs/architecture.md).
struct ImuNoiseOverrides {
  bool acc_noise_density = false;
  bool gyro_noise_density = false;
  bool acc_random_walk = false;
  bool gyro_random_walk = false;
  bool any() const { return acc_noise_density || gyro_noise_density || acc_random_walk || gyro_random_walk; }
};

/// Parameters of the imu/ module.
struct ImuOptions {
  double acc_noise_density = DefaultImuNoise::kAccNoiseDensity;    ///< σ_na [m/s^2/sqrt(Hz)] (3.13)
  double gyro_noise_density = DefaultImuNoise::kGyroNoiseDensity;  ///< σ_nω [rad/s/sqrt(Hz)] (3.14)
  double acc_random_walk = DefaultImuNoise::kAccRandomWalk;        ///< σ_ba [m/s^3/sqrt(Hz)] (3.15)
  double gyro_random_walk = DefaultImuNoise::kGyroRandomWalk;      ///< σ_bω [rad/s^2/sqrt(Hz)] (3.16)
  /// Not a key: which noise values were set by a configuration file (keysLoaded()) or by the
  /// caller, and so win over the rig's (see ImuNoiseOverrides).
  ImuNoiseOverrides noise_overrides;
  double gravity_magnitude = 9.81;         ///< |g_w| [m/s^2]; g_w = (0, 0, −|g|)
  /// Re-propagate the preintegration from the stored samples when the accelerometer bias
  /// estimate moves farther than this from the linearization point [m/s^2] (3.2.2).
  double repropagate_acc_bias_threshold = 0.1;
  /// Same for the gyroscope bias [rad/s].
  double repropagate_gyro_bias_threshold = 0.01;
  /// Same for the online IMU intrinsics (App. B.3): an entry of L_a or L_ω this far from the
  /// intrinsics the deltas were integrated with [-]. The deltas are linear in L_a but not in L_ω.
  double repropagate_intrinsics_threshold = 0.002;
  /// Accelerometer scale/misalignment L_a (3.8, 3.10), must be lower triangular.
  Eigen::Matrix3d L_a = Eigen::Matrix3d::Identity();
  /// Gyroscope scale/misalignment L_ω (3.9, 3.10), full.
  Eigen::Matrix3d L_w = Eigen::Matrix3d::Identity();
  /// Not a key: which intrinsics Jacobians the preintegrator propagates besides the bias
  /// Jacobian — the back-end sets it from window.calibration.imu_intrinsics, so that a window
  /// that estimates none does not pay for them (the 15 columns of B.76-B.82 cost about a fifth of
  /// a step). ImuFactor::create refuses a preintegration without the Jacobian its model needs.
  ImuIntrinsicsEstimation intrinsics_jacobians = ImuIntrinsicsEstimation::kNone;
  /// Samples kept by the IMU-rate propagator for re-propagation (3.5.3) [samples].
  int propagator_buffer_size = 4000;
  /// Physical limits of a reading: a sample with any axis beyond them is rejected as corrupt
  /// input (Estimator::addImu), like a non-finite one. The defaults are the widest ranges of
  /// common MEMS IMUs, ±16 g (160 m/s^2) and ±2000 deg/s (35 rad/s); a sensor with a wider
  /// range needs them raised [m/s^2], [rad/s].
  double max_acc_m_s2 = 160.0;
  double max_gyro_rad_s = 35.0;

  template <class V>
  void visitFields(V& v) {
    // The four noise keys: the rig's values (imu0/sensor.yaml) are used unless a config file sets them.
    v("acc_noise_density", acc_noise_density,
      "[m/s^2/sqrt(Hz)] accelerometer white noise density; set in a config file it overrides the dataset's "
      "imu0/sensor.yaml",
      Constraint::positive());
    v("gyro_noise_density", gyro_noise_density,
      "[rad/s/sqrt(Hz)] gyroscope white noise density; set in a config file it overrides imu0/sensor.yaml",
      Constraint::positive());
    v("acc_random_walk", acc_random_walk,
      "[m/s^3/sqrt(Hz)] accelerometer bias random walk; set in a config file it overrides imu0/sensor.yaml",
      Constraint::positive());
    v("gyro_random_walk", gyro_random_walk,
      "[rad/s^2/sqrt(Hz)] gyroscope bias random walk; set in a config file it overrides imu0/sensor.yaml",
      Constraint::positive());
    v("gravity_magnitude", gravity_magnitude, "[m/s^2] magnitude of gravity", Constraint::range(9.0, 10.5));
    v("repropagate_acc_bias_threshold", repropagate_acc_bias_threshold,
      "[m/s^2] accelerometer bias change that triggers re-propagation", Constraint::positive());
    v("repropagate_gyro_bias_threshold", repropagate_gyro_bias_threshold,
      "[rad/s] gyroscope bias change that triggers re-propagation", Constraint::positive());
    v("repropagate_intrinsics_threshold", repropagate_intrinsics_threshold,
      "[-] change of an entry of L_a or L_w (online IMU intrinsics) that triggers re-propagation",
      Constraint::positive());
    v("L_a", L_a, "[-] accelerometer scale/misalignment (lower triangular), thesis 3.8");
    v("L_w", L_w, "[-] gyroscope scale/misalignment (full), thesis 3.9");
    v("propagator_buffer_size", propagator_buffer_size, "[samples] IMU samples buffered for re-propagation",
      Constraint::range(16, 1e6));
    v("max_acc_m_s2", max_acc_m_s2, "[m/s^2] accelerometer readings beyond this on any axis are rejected",
      Constraint::range(10.5, 1e6));  // at least gravity
    v("max_gyro_rad_s", max_gyro_rad_s, "[rad/s] gyroscope readings beyond this on any axis are rejected",
      Constraint::range(0.1, 1e6));
  }

  /// Cross-field checks: L_a lower triangular, both intrinsics well conditioned.
  Status validate() const;

  /// Gravity in the world frame (z up) [m/s^2].
  Eigen::Vector3d gravity() const { return Eigen::Vector3d(0.0, 0.0, -gravity_magnitude); }

  /// Called by the config loader (io/config.h) with the keys a file set in this section: marks
  /// the noise values among them as overrides.
  void keysLoaded(const std::vector<std::string>& keys);

  /// Sets one noise value and marks it as an override (what a config file key does); an error
  /// for a key that is not one of the four noise keys.
  Status overrideNoise(const std::string& key, double value);

  /// The noise precedence: the calibration's values (imu0/sensor.yaml or the defaults), except
  /// those marked in noise_overrides, which keep this struct's values.
  ImuOptions withNoiseFrom(const ImuCalibration& calib) const;

  /// One line naming each noise value and where it came from, e.g.
  /// "acc_noise_density 0.002 (imu0/sensor.yaml), ..." (`calib_source` empty: "default").
  std::string describeNoise(const std::string& calib_source) const;
};

/// Bias- and intrinsics-corrected accelerometer reading L_a (â − b_a) [m/s^2] (3.11 without noise).
inline Eigen::Vector3d correctAcc(const Eigen::Matrix3d& L_a, const Eigen::Vector3d& acc,
                                  const Eigen::Vector3d& b_a) {
  return L_a * (acc - b_a);
}

/// Bias- and intrinsics-corrected gyroscope reading L_ω (ω̂ − b_ω) [rad/s] (3.12 without noise).
inline Eigen::Vector3d correctGyro(const Eigen::Matrix3d& L_w, const Eigen::Vector3d& gyro,
                                   const Eigen::Vector3d& b_w) {
  return L_w * (gyro - b_w);
}

/// Forward measurement model (3.6)-(3.7) with L = (diag(s) M)^-1: the noise-free readings that an
/// IMU with intrinsics L_a, L_ω and biases would produce for a true specific force f_b = R_wb^T
/// (a_w − g_w) and angular rate ω_b. Used by simulators and tests.
inline void measureImu(const Eigen::Matrix3d& L_a, const Eigen::Matrix3d& L_w, const Eigen::Vector3d& f_b,
                       const Eigen::Vector3d& omega_b, const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_w,
                       Eigen::Vector3d* acc, Eigen::Vector3d* gyro) {
  *acc = L_a.inverse() * f_b + b_a;
  *gyro = L_w.inverse() * omega_b + b_w;
}

}  // namespace msvio
