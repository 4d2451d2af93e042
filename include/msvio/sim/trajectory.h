#pragma once
/// @file Simulated body trajectories with exact first and second derivatives.
///
/// Every trajectory is represented by six twice-differentiable scalar channels: the body
/// position p_wb = (x, y, z) [m] and ZYX Euler angles (roll φ, pitch θ, yaw ψ) [rad] with
/// R_wb = Rz(ψ) Ry(θ) Rx(φ) (thesis A.4). From the channel values and their first and second
/// time derivatives the base class computes the full kinematic state, including the body angular
/// velocity ω_b = vee(R_wbᵀ Ṙ_wb) and angular acceleration α_b = vee(Ṙᵀ Ṙ + Rᵀ R̈), which the IMU
/// simulator (imu_sim.h) needs. Representations:
///  - HarmonicTrajectory: each channel c0 + c1 t + Σ A sin(2π f t + φ) — covers the thesis toy
///    trajectory (eq. 5.10-5.13), circles, hover with small perturbations and Lissajous
///    EuRoC-like flights; optional exact velocity-aligned yaw ψ = atan2(v_y, v_x) + offset.
///  - SplineTrajectory: C2 piecewise-quintic Hermite channels through waypoints (with optional
///    full stops), with fixed or velocity-aligned yaw and optional multirotor-like tilt.
/// Euler angles are singular at pitch ±90°; simulated drones stay far from it.

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "msvio/core/pose.h"
#include "msvio/core/status.h"

namespace msvio::sim {

/// Gravity in the world frame [m/s^2] (docs/conventions.md).
inline Eigen::Vector3d gravityWorld() { return Eigen::Vector3d(0.0, 0.0, -9.81); }

/// Kinematic state of the body at one time.
struct KinematicState {
  double t = 0.0;                                         ///< [s]
  Pose T_wb;                                              ///< body pose in the world
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();          ///< velocity in world [m/s]
  Eigen::Vector3d a_w = Eigen::Vector3d::Zero();          ///< acceleration in world [m/s^2]
  Eigen::Vector3d omega_b = Eigen::Vector3d::Zero();      ///< angular velocity in body [rad/s]
  Eigen::Vector3d alpha_b = Eigen::Vector3d::Zero();      ///< angular acceleration in body [rad/s^2]
};

/// A 3-vector channel group with derivatives up to the third (jerk; only used for yaw alignment).
struct ChannelDerivs {
  Eigen::Vector3d d0 = Eigen::Vector3d::Zero();
  Eigen::Vector3d d1 = Eigen::Vector3d::Zero();
  Eigen::Vector3d d2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d d3 = Eigen::Vector3d::Zero();
};

/// R = Rz(ψ)Ry(θ)Rx(φ) for e = (φ, θ, ψ); with the derivatives of e it also returns Ṙ and R̈.
void eulerZyxToRotation(const ChannelDerivs& e, Eigen::Matrix3d* R, Eigen::Matrix3d* R_dot,
                        Eigen::Matrix3d* R_ddot);

/// Common interface: pose and derivatives at any time in [startTime(), endTime()].
class SimTrajectory {
 public:
  virtual ~SimTrajectory() = default;
  virtual double startTime() const = 0;  ///< [s]
  virtual double endTime() const = 0;    ///< [s]
  /// Full kinematic state at t [s] (t is clamped to the valid interval).
  KinematicState evaluate(double t) const;

  /// Position p_wb(t) and its derivatives [m, m/s, m/s^2, m/s^3].
  virtual ChannelDerivs position(double t) const = 0;
  /// Euler angles (roll, pitch, yaw)(t) and derivatives; `pos` is position(t) (for yaw alignment).
  virtual ChannelDerivs euler(double t, const ChannelDerivs& pos) const = 0;
};

/// One harmonic term A sin(2π f t + φ).
struct Harmonic {
  double amplitude = 0.0;  ///< A [m or rad]
  double freq_hz = 0.0;    ///< f [Hz]
  double phase = 0.0;      ///< φ [rad]
};

/// c0 + c1 t + Σ harmonics, analytic derivatives of any order.
struct HarmonicChannel {
  double c0 = 0.0;  ///< offset [m or rad]
  double c1 = 0.0;  ///< linear rate [m/s or rad/s]
  std::vector<Harmonic> terms;
  /// Derivative of order k (0..3) at t.
  double eval(double t, int k) const;
};

/// Analytic trajectory from six harmonic channels.
class HarmonicTrajectory final : public SimTrajectory {
 public:
  /// channels: x, y, z, roll, pitch, yaw. If velocity_aligned_yaw, the yaw channel is replaced by
  /// atan2(v_y, v_x) + yaw_offset (exact derivatives; the horizontal speed must stay > 0).
  HarmonicTrajectory(std::vector<HarmonicChannel> channels, double t0, double t1,
                     bool velocity_aligned_yaw = false, double yaw_offset = 0.0);
  double startTime() const override { return t0_; }
  double endTime() const override { return t1_; }
  ChannelDerivs position(double t) const override;
  ChannelDerivs euler(double t, const ChannelDerivs& pos) const override;

 private:
  std::vector<HarmonicChannel> ch_;
  double t0_, t1_;
  bool velocity_aligned_yaw_;
  double yaw_offset_;
};

/// Thesis toy trajectory (eq. 5.10-5.13), 0 <= t <= duration (5 s in the thesis):
/// p = (cos(2πt/1.5), sin(2πt/1.5), t + 3), φ = 0, θ = 0.1 sin(2πt/0.3), ψ = π/2 + sin(2πt/1.5).
std::unique_ptr<SimTrajectory> makeToyTrajectory(double duration_s = 5.0);

/// Counter-clockwise circle of `radius` [m] around `center` at `speed` [m/s]; yaw velocity-aligned
/// (tangent) or fixed at `fixed_yaw` [rad]. Optional vertical oscillation for IMU excitation.
std::unique_ptr<SimTrajectory> makeCircleTrajectory(const Eigen::Vector3d& center, double radius,
                                                    double speed, double duration_s,
                                                    bool velocity_aligned_yaw, double fixed_yaw = 0.0,
                                                    double z_amplitude = 0.0, double z_freq_hz = 0.0);

/// Hover at `p` with yaw `yaw` and small smooth position/attitude perturbations
/// (amplitudes [m] and [rad]; 0 gives a perfectly static body).
std::unique_ptr<SimTrajectory> makeHoverTrajectory(const Eigen::Vector3d& p, double yaw,
                                                   double duration_s, double pos_amplitude = 0.0,
                                                   double att_amplitude = 0.0);

/// EuRoC V1-like excitation: Lissajous figure in a box of half-extents `half_extent` [m]
/// around `center`, with yaw, roll and pitch oscillations. Typical speeds 0.3-1 m/s.
std::unique_ptr<SimTrajectory> makeLissajousTrajectory(const Eigen::Vector3d& center,
                                                       const Eigen::Vector3d& half_extent,
                                                       double base_freq_hz, double duration_s,
                                                       double yaw_amplitude, double tilt_amplitude);

/// C2 piecewise-quintic Hermite interpolant of one scalar channel.
class QuinticSpline1D {
 public:
  QuinticSpline1D() = default;
  /// Knots t (strictly increasing) with value, first and second derivative at each knot.
  QuinticSpline1D(std::vector<double> t, std::vector<double> y, std::vector<double> dy,
                  std::vector<double> ddy);
  /// Derivatives at knots from (non-uniform) central differences: first derivative of the local
  /// quadratic through three neighbours, second derivative the divided difference; zero at
  /// the ends if `rest_at_ends`.
  static QuinticSpline1D fromSamples(const std::vector<double>& t, const std::vector<double>& y,
                                     bool rest_at_ends);
  /// Derivative of order k (0..3) at t (clamped; constant extrapolation outside the knots).
  double eval(double t, int k) const;
  double front() const { return t_.front(); }
  double back() const { return t_.back(); }
  bool empty() const { return t_.empty(); }

 private:
  std::vector<double> t_, y_, dy_, ddy_;
};

/// One waypoint of a spline trajectory.
struct Waypoint {
  double t = 0.0;                                 ///< [s]
  Eigen::Vector3d p = Eigen::Vector3d::Zero();    ///< [m]
  double yaw = 0.0;                               ///< [rad], used when yaw mode is fixed
  bool stop = false;                              ///< zero velocity and acceleration here
};

/// How a spline trajectory's yaw is chosen.
enum class YawMode {
  kFixed,          ///< waypoint yaw values, interpolated
  kVelocityAligned ///< heading of travel at each knot (chord direction), interpolated
};

/// Spline trajectory: x, y, z, roll, pitch, yaw channels.
class SplineTrajectory final : public SimTrajectory {
 public:
  explicit SplineTrajectory(std::vector<QuinticSpline1D> channels);
  double startTime() const override { return ch_[0].front(); }
  double endTime() const override { return ch_[0].back(); }
  ChannelDerivs position(double t) const override;
  ChannelDerivs euler(double t, const ChannelDerivs& pos) const override;

 private:
  std::vector<QuinticSpline1D> ch_;
};

/// Builds a spline through >= 2 waypoints. Velocities and accelerations at ordinary knots come
/// from central differences, stops and the two ends are at rest. If `tilt`, roll and pitch follow
/// a multirotor's thrust direction (body z ∥ a_w − g_w), sampled every `tilt_dt` [s] and splined.
Result<std::unique_ptr<SimTrajectory>> makeWaypointTrajectory(const std::vector<Waypoint>& wps,
                                                              YawMode yaw_mode, bool tilt,
                                                              double tilt_dt = 0.05);

/// Square of side `side` [m] at height `z` with a full (aggressive) stop at each corner (5.4.1):
/// each side takes `segment_s` [s], each stop lasts `pause_s` [s]; `laps` repetitions.
std::vector<Waypoint> squareStopsWaypoints(const Eigen::Vector3d& corner0, double side,
                                           double segment_s, double pause_s, int laps, double yaw);

/// Takeoff from rest at `ground` (body on the floor), climb to `height` [m] above it, hover
/// `hover_s` [s], fly `forward` [m] along x and back, land; climb/descent each take `climb_s`.
std::vector<Waypoint> takeoffHoverLandWaypoints(const Eigen::Vector3d& ground, double height,
                                                double climb_s, double hover_s, double forward,
                                                double yaw);

}  // namespace msvio::sim
