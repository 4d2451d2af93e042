#pragma once
/// @file Options of the auxiliary estimator (aux/aux_estimator.h, thesis 4.3), in a header of
/// their own so that configuration code does not pull the estimator in.

#include "msvio/aux/attitude_filter.h"
#include "msvio/aux/depth_velocity.h"
#include "msvio/aux/flow_velocity.h"
#include "msvio/aux/range_altitude.h"
#include "msvio/aux/ukf.h"
#include "msvio/core/params.h"

namespace msvio {

struct AuxOptions {
  // Initial covariance (4.39).
  double sigma_z0_m = 0.02;       ///< σ_z0 [m]
  /// The UKF counts as initialized (Table 4.1: what pre-rest / pre-nonideal wait for) this long
  /// after its start, once its altitude has averaged a few range readings [s].
  double ready_after_s = 0.25;
  double sigma_v0_m_s = 0.05;     ///< σ_v0 of each velocity component [m/s]
  double sigma_ba0_m_s2 = 0.1;    ///< σ_ba0 of each bias component [m/s²]
  // Process noise (4.43)-(4.44), as densities: Δt n has variance σ² Δt.
  double acc_noise_density = 0.05;    ///< σ_a [m/s²/√Hz]
  double acc_bias_random_walk = 2e-3; ///< σ_b [m/s³/√Hz]
  // Horizontal velocity observation noise (4.49)-(4.50), added to the flow's own covariance.
  int velocity_std_window = 10;       ///< N, flow velocities in the running deviation [-]
  double velocity_sigma_base = 0.02;  ///< s_base [m/s]
  double velocity_sigma_scale = 1.0;  ///< s_scale [-]
  /// The running deviation of (4.49) from second differences (flowVelocityDeviation), so that
  /// accelerating is not taken for noise; false: the thesis' deviation about the mean, which on
  /// the mid-air failure flight let the UKF velocity lag the flow by 0.24 m/s (docs/aux.md).
  bool velocity_std_detrend = true;
  /// Chi-square gate on the velocity innovation (2 dof; ≤ 0: off) [-].
  double velocity_gate = 20.0;
  /// After this many consecutive gated velocities the next one is used ungated: the filter, not
  /// the camera, is then wrong (e.g. started at rest while moving) [-].
  int velocity_gate_streak = 5;
  // Zero-velocity update while clamped at rest and the IMU is still (not in the thesis; the
  // issue's at-rest bound: the range noise otherwise moves the altitude by ~1 cm on the ground).
  double zero_velocity_sigma_m_s = 0.01;  ///< σ of the v = 0 observation [m/s]; ≤ 0: off
  int stationary_window = 20;             ///< IMU samples of the stillness test [-]
  double stationary_acc_m_s2 = 0.05;      ///< |mean(|â|) − g| below this [m/s²]
  double stationary_gyro_rad_s = 0.05;    ///< mean |ω̂ − b_ω| below this [rad/s]
  /// and the altitude's least-squares slope over the last 0.5 s below this (an IMU alone cannot
  /// tell rest from a steady descent) [m/s]
  double stationary_climb_m_s = 0.03;
  /// Hold the published height at rest too (Table 4.1 holds x, y and yaw), once the filter is
  /// ready and while the stillness test of the zero-velocity update passes: with v = 0 observed the UKF
  /// altitude is a running mean of the range readings, and its convergence moved the output on the ground
  /// by 1.8-5.7 mm on the takeoff flight's 5 seeds (the bound is 2 mm), the vehicle not at all
  /// (docs/aux.md). Not in the thesis.
  bool hold_height_at_rest = true;
  /// After the rest, the held height's offset to the UKF altitude fades out with this time
  /// constant (0: at once) [s].
  double height_release_s = 1.0;
  // Attitude uncertainty reported with the state (the complementary filter has none of its own).
  double sigma_roll_pitch_rad = 0.01;   ///< [rad]
  double yaw_random_walk = 2e-3;        ///< growth of σ_yaw after the start [rad/√s]
  UnscentedOptions unscented;
  RangeAltitudeOptions altitude;
  FlowVelocityOptions flow;
  DepthVelocityOptions depth;
  AttitudeFilterOptions attitude;

  template <class V>
  void visitFields(V& v) {
    v("sigma_z0_m", sigma_z0_m, "[m] initial altitude sigma (4.39)", Constraint::positive());
    v("ready_after_s", ready_after_s, "[s] the UKF counts as initialized this long after its start",
      Constraint::nonNegative());
    v("sigma_v0_m_s", sigma_v0_m_s, "[m/s] initial velocity sigma (4.39)", Constraint::positive());
    v("sigma_ba0_m_s2", sigma_ba0_m_s2, "[m/s^2] initial accelerometer-bias sigma (4.39)", Constraint::positive());
    v("acc_noise_density", acc_noise_density, "[m/s^2/sqrt(Hz)] UKF acceleration process noise (4.44)",
      Constraint::positive());
    v("acc_bias_random_walk", acc_bias_random_walk, "[m/s^3/sqrt(Hz)] UKF bias process noise (4.44)",
      Constraint::positive());
    v("velocity_std_window", velocity_std_window, "[-] N of the running velocity deviation (4.49)",
      Constraint::range(2, 1000));
    v("velocity_sigma_base", velocity_sigma_base, "[m/s] s_base of the velocity noise (4.50)",
      Constraint::positive());
    v("velocity_sigma_scale", velocity_sigma_scale, "[-] s_scale of the velocity noise (4.50)",
      Constraint::nonNegative());
    v("velocity_std_detrend", velocity_std_detrend,
      "[bool] running velocity deviation (4.49) from second differences (false: about the mean, the "
      "thesis')");
    v("velocity_gate", velocity_gate,
      "[-] chi-square gate of the velocity update (planar flow: 2 dof, depth: 3 dof; <= 0 off)");
    v("velocity_gate_streak", velocity_gate_streak,
      "[-] consecutive gated velocities after which the next is used ungated", Constraint::range(0, 1000));
    v("zero_velocity_sigma_m_s", zero_velocity_sigma_m_s,
      "[m/s] sigma of the zero-velocity update at rest while the IMU is still (<= 0: off)");
    v("stationary_window", stationary_window, "[-] IMU samples of the stillness test", Constraint::range(1, 10000));
    v("stationary_acc_m_s2", stationary_acc_m_s2, "[m/s^2] stillness: |mean |acc| - g| below this",
      Constraint::positive());
    v("stationary_gyro_rad_s", stationary_gyro_rad_s, "[rad/s] stillness: mean |gyro - bias| below this",
      Constraint::positive());
    v("stationary_climb_m_s", stationary_climb_m_s,
      "[m/s] stillness: altitude slope over the last 0.5 s below this", Constraint::positive());
    v("hold_height_at_rest", hold_height_at_rest,
      "[bool] hold the published height at rest like x, y and yaw, once the filter is ready and while still");
    v("height_release_s", height_release_s,
      "[s] time constant of the held height's offset fading out after the rest (0: at once)",
      Constraint::nonNegative());
    v("sigma_roll_pitch_rad", sigma_roll_pitch_rad, "[rad] roll/pitch sigma reported with the state",
      Constraint::positive());
    v("yaw_random_walk", yaw_random_walk, "[rad/sqrt(s)] growth of the reported yaw sigma",
      Constraint::nonNegative());
    v.section("unscented", unscented, "unscented transform");
    v.section("altitude", altitude, "rangefinder altitude (4.3.2)");
    v.section("flow", flow, "downward-camera flow velocity (4.3.1)");
    v.section("depth", depth, "depth-aided 3D velocity (7.3, 7.5)");
    v.section("attitude", attitude, "complementary attitude filter (4.3.4)");
  }
};

}  // namespace msvio
