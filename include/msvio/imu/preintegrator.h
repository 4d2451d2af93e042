#pragma once
/// @file IMU preintegration with midpoint integration (thesis 3.2.2-3.2.4, App. B.2).
///
/// Nominal motion deltas between the first and the last sample, expressed in the body frame of
/// the first sample (3.31)-(3.33):
///   γ = q_i^-1 ⊗ q_j,   β = R_i^T (v_j − v_i − g ΔT),   α = R_i^T (p_j − p_i − v_i ΔT − ½ g ΔT²).
/// One midpoint step from sample k−1 to k (B.27)-(B.31), biases held at the linearization point:
///   ω̄ = L_ω (½(ω̂_{k−1} + ω̂_k) − b̄_ω),  γ_k = γ_{k−1} ⊗ Exp(ω̄ Δt),
///   ā = ½ [R(γ_{k−1}) L_a (â_{k−1} − b̄_a) + R(γ_k) L_a (â_k − b̄_a)],
///   α_k = α_{k−1} + β_{k−1} Δt + ½ ā Δt²,   β_k = β_{k−1} + ā Δt.
/// Error state δx = [δα δβ δθ δb_a δb_ω] (15), with γ = γ̄ ⊗ Exp(δθ) (3.37)-(3.42), propagated as
/// δx_k = F_k δx_{k−1} + G_k n_k (3.59, B.32-B.49). F and G here are the EXACT linearization of
/// the discrete midpoint step: F_θθ = Exp(ω̄Δt)^T and F_θbω = −Δt J_r(ω̄Δt) L_ω; the thesis's
/// I − Δt[ω̄]× and −Δt L_ω (B.40-B.41) are their first-order truncations.
/// Covariance P_k = F P F^T + G Q G^T, P_0 = 0 (3.64)-(3.66); bias Jacobian J = Π F (3.63), of
/// which only the bias columns are kept (3.69)-(3.71). First-order bias correction (3.77)-(3.79).
/// IMU intrinsics (App. B.3): the error state extended by [δl_a δl_ω] (B.54, vectors of
/// sensors/imu_intrinsics.h), constant over the interval (B.71-B.72), adds the columns
/// F_l = [F_αl; F_βl; F_θl] to F (B.76-B.81); J_l = ∂[α β θ]/∂[l_a l_ω] is propagated with them
/// like the bias Jacobian (B.82-B.85). α and β are linear in l_a (γ does not depend on it), so the
/// l_a columns are exact; the l_ω columns are first order (γ is not linear in L_ω), and
/// repropagate() re-integrates at new intrinsics as it does at new biases.

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "msvio/core/measurements.h"
#include "msvio/core/status.h"
#include "msvio/core/time.h"
#include "msvio/imu/imu_options.h"
#include "msvio/sensors/imu_intrinsics.h"

namespace msvio {

/// Error-state indices inside the 15-vector [δα δβ δθ δb_a δb_ω].
enum ImuErrorIndex : int { kIdxAlpha = 0, kIdxBeta = 3, kIdxTheta = 6, kIdxBa = 9, kIdxBw = 12 };

using Matrix15d = Eigen::Matrix<double, 15, 15>;

/// Nominal motion deltas (α, β, γ).
struct ImuDelta {
  Eigen::Vector3d alpha = Eigen::Vector3d::Zero();          ///< [m]
  Eigen::Vector3d beta = Eigen::Vector3d::Zero();           ///< [m/s]
  Eigen::Quaterniond gamma = Eigen::Quaterniond::Identity();  ///< rotation R_{b_i b_k}
};

/// Linearization of one midpoint step, F = [[A, B], [0, I]] (B.32) and the noise map G (B.42).
/// A acts on [δα δβ δθ], B on [δb_a δb_ω]; the bias rows of F are identity and those of G are Δt I.
/// B_l: the columns of F for the intrinsics [δl_a (6) δl_ω (9)] (B.76-B.81), filled only when
/// with_intrinsics is set (it is most of a step's Jacobian cost and unused when none are estimated).
struct MidpointStepJacobians {
  bool with_intrinsics = true;  ///< input: fill B_l
  Eigen::Matrix<double, 9, 9> A;
  Eigen::Matrix<double, 9, 6> B;
  Eigen::Matrix<double, 9, kImuIntrinsicsDim> B_l;
  Eigen::Matrix<double, 9, 3> G_na;  ///< effect of accelerometer noise n_a on [δα δβ δθ]
  Eigen::Matrix<double, 9, 3> G_nw;  ///< effect of gyroscope noise n_ω on [δα δβ δθ]
};

/// One midpoint step (B.27)-(B.31) from `in` over samples s0 → s1 (dt = s1.t − s0.t > 0 [s]),
/// with biases b_a, b_ω and intrinsics L_a, L_ω. Fills `jac` (optional) with F and G (B.32-B.49).
void midpointStep(const ImuDelta& in, const ImuSample& s0, const ImuSample& s1, double dt,
                  const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_w, const Eigen::Matrix3d& L_a,
                  const Eigen::Matrix3d& L_w, ImuDelta* out, MidpointStepJacobians* jac);

/// Linear interpolation of an IMU sample at time t between a (t_a ≤ t) and b (t ≤ t_b).
ImuSample interpolateImuSample(const ImuSample& a, const ImuSample& b, Timestamp t_ns);

/// Preintegrates the body-frame IMU samples between two keyframes.
///
/// The raw samples are kept so that the deltas can be re-propagated when the bias estimate moves
/// far from the linearization point (first-order correction is only valid near it).
class Preintegrator {
 public:
  /// Bias Jacobian: rows [α β θ], columns [b_a b_ω] (3.69)-(3.71).
  using BiasJacobian = Eigen::Matrix<double, 9, 6>;
  /// Intrinsics Jacobian: rows [α β θ], columns [l_a (6) l_ω (9)] (B.82-B.85; J_θla = 0).
  using IntrinsicsJacobian = Eigen::Matrix<double, 9, kImuIntrinsicsDim>;

  Preintegrator(const ImuOptions& options, const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_w);

  /// Clears the deltas and starts a new interval at `first` with linearization biases b_a, b_ω.
  void reset(const ImuSample& first, const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_w);

  /// Starts the interval at `first` (keeps the current linearization biases).
  void start(const ImuSample& first);

  /// Integrates one midpoint step from the previous sample to `s`. Samples with the same time
  /// stamp as the previous one are ignored; a sample older than the previous one is an error.
  Status addSample(const ImuSample& s);

  /// Builds a preintegration over exactly [t0, t1] from a time-sorted buffer that covers it,
  /// interpolating the boundary samples when t0 / t1 fall between samples.
  static Result<Preintegrator> fromBuffer(const ImuOptions& options, const std::vector<ImuSample>& buffer,
                                          Timestamp t0_ns, Timestamp t1_ns, const Eigen::Vector3d& b_a,
                                          const Eigen::Vector3d& b_w);

  /// Re-integrates every stored sample with new linearization biases.
  void repropagate(const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_w);
  /// Re-integrates every stored sample with new linearization biases and intrinsics (B.3).
  void repropagate(const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_w, const Eigen::Matrix3d& L_a,
                   const Eigen::Matrix3d& L_w);

  /// True when (b_a, b_ω) is farther from the linearization biases than the option thresholds.
  bool needsRepropagation(const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_w) const;
  /// The same, or an entry of L_a or L_ω farther than repropagate_intrinsics_threshold from the
  /// linearization intrinsics.
  bool needsRepropagation(const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_w, const Eigen::Matrix3d& L_a,
                          const Eigen::Matrix3d& L_w) const;

  /// Re-propagates if needsRepropagation(); returns whether it did.
  bool repropagateIfNeeded(const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_w);
  bool repropagateIfNeeded(const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_w, const Eigen::Matrix3d& L_a,
                           const Eigen::Matrix3d& L_w);

  /// First-order bias-corrected deltas α′, β′, γ′ (3.77)-(3.79) at biases b_a, b_ω.
  ImuDelta corrected(const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_w) const;

  const ImuDelta& delta() const { return delta_; }
  /// Covariance of [δα δβ δθ δb_a δb_ω] (3.64).
  const Matrix15d& covariance() const { return P_; }
  const BiasJacobian& biasJacobian() const { return J_bias_; }
  /// ∂[α; β]/∂s for an accelerometer scale correction L_a' = (I + diag(s)) L_a at s = 0 (B.3,
  /// diagonal part). Exact: the deltas are linear in s. Propagated only with
  /// options().intrinsics_jacobians == kAccScale (zero otherwise; see intrinsicsJacobians()).
  const Eigen::Matrix<double, 6, 3>& accScaleJacobian() const { return J_acc_scale_; }
  /// ∂[α; β; θ]/∂[l_a; l_ω] at the linearization intrinsics (B.82-B.85): exact in l_a, first
  /// order in l_ω. Propagated only with options().intrinsics_jacobians == kFull.
  const IntrinsicsJacobian& intrinsicsJacobian() const { return J_intrinsics_; }
  /// Which of the two Jacobians above is propagated (ImuOptions::intrinsics_jacobians).
  ImuIntrinsicsEstimation intrinsicsJacobians() const { return options_.intrinsics_jacobians; }
  /// Propagates `which` from now on; a change re-integrates the stored samples (at the same
  /// linearization point) so that the Jacobian covers the whole interval.
  void setIntrinsicsJacobians(ImuIntrinsicsEstimation which);
  Eigen::Ref<const Eigen::Matrix3d> J_alpha_ba() const { return J_bias_.block<3, 3>(kIdxAlpha, 0); }
  Eigen::Ref<const Eigen::Matrix3d> J_alpha_bw() const { return J_bias_.block<3, 3>(kIdxAlpha, 3); }
  Eigen::Ref<const Eigen::Matrix3d> J_beta_ba() const { return J_bias_.block<3, 3>(kIdxBeta, 0); }
  Eigen::Ref<const Eigen::Matrix3d> J_beta_bw() const { return J_bias_.block<3, 3>(kIdxBeta, 3); }
  Eigen::Ref<const Eigen::Matrix3d> J_theta_bw() const { return J_bias_.block<3, 3>(kIdxTheta, 3); }

  const Eigen::Vector3d& linearizationAccBias() const { return b_a_; }
  const Eigen::Vector3d& linearizationGyroBias() const { return b_w_; }
  /// The intrinsics the deltas were integrated with (options().L_a, L_w; repropagate() moves them).
  const Eigen::Matrix3d& linearizationAccIntrinsics() const { return options_.L_a; }
  const Eigen::Matrix3d& linearizationGyroIntrinsics() const { return options_.L_w; }
  const ImuOptions& options() const { return options_; }
  const std::vector<ImuSample>& samples() const { return samples_; }
  Timestamp startTime() const { return samples_.empty() ? 0 : samples_.front().t_ns; }
  Timestamp endTime() const { return samples_.empty() ? 0 : samples_.back().t_ns; }
  /// ΔT = t_j − t_i [s].
  double deltaT() const { return sum_dt_; }
  /// Number of midpoint steps integrated.
  int numSteps() const { return static_cast<int>(samples_.size()) - 1; }

 private:
  void integrateStep(const ImuSample& s0, const ImuSample& s1, double dt);

  ImuOptions options_;         // its L_a, L_w: the linearization point of the intrinsics
  Eigen::Vector3d b_a_, b_w_;  // linearization point of the biases
  ImuDelta delta_;
  Matrix15d P_ = Matrix15d::Zero();
  BiasJacobian J_bias_ = BiasJacobian::Zero();
  Eigen::Matrix<double, 6, 3> J_acc_scale_ = Eigen::Matrix<double, 6, 3>::Zero();
  IntrinsicsJacobian J_intrinsics_ = IntrinsicsJacobian::Zero();
  double sum_dt_ = 0.0;
  std::vector<ImuSample> samples_;
  // Continuous-time noise variances [σ²], cached from options_.
  double var_na_, var_nw_, var_ba_, var_bw_;
};

}  // namespace msvio
