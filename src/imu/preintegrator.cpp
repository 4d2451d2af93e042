#include "msvio/imu/preintegrator.h"

#include <algorithm>
#include <cmath>

#include "msvio/core/so3.h"

namespace msvio {

Status ImuOptions::validate() const {
  if (L_a(0, 1) != 0.0 || L_a(0, 2) != 0.0 || L_a(1, 2) != 0.0) {
    return Status::Error("parameter 'L_a': must be lower triangular (thesis 3.10)");
  }
  const double det_a = L_a.determinant();
  const double det_w = L_w.determinant();
  if (!(std::abs(det_a) > 1e-6)) return Status::Errorf("parameter 'L_a': singular (det {})", det_a);
  if (!(std::abs(det_w) > 1e-6)) return Status::Errorf("parameter 'L_w': singular (det {})", det_w);
  return Status::Ok();
}

void midpointStep(const ImuDelta& in, const ImuSample& s0, const ImuSample& s1, double dt,
                  const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_w, const Eigen::Matrix3d& L_a,
                  const Eigen::Matrix3d& L_w, ImuDelta* out, MidpointStepJacobians* jac) {
  // (B.27)-(B.28): average bias-compensated rate, rotation increment.
  const Eigen::Vector3d w_avg = L_w * (0.5 * (s0.gyro + s1.gyro) - b_w);
  const Eigen::Vector3d phi = w_avg * dt;
  const Eigen::Quaterniond dq = expQuat(phi);
  const Eigen::Matrix3d R0 = in.gamma.toRotationMatrix();
  Eigen::Quaterniond gamma1 = in.gamma * dq;
  gamma1.normalize();
  const Eigen::Matrix3d R1 = gamma1.toRotationMatrix();
  // (B.29): average acceleration in the frame of the first sample of the interval.
  const Eigen::Vector3d f0 = L_a * (s0.acc - b_a);
  const Eigen::Vector3d f1 = L_a * (s1.acc - b_a);
  const Eigen::Vector3d a_avg = 0.5 * (R0 * f0 + R1 * f1);
  // (B.30)-(B.31).
  out->alpha = in.alpha + in.beta * dt + 0.5 * a_avg * dt * dt;
  out->beta = in.beta + a_avg * dt;
  out->gamma = gamma1;
  if (jac == nullptr) return;

  // (B.32)-(B.49), exact for the discrete step: δθ_k = Exp(φ)^T δθ_{k−1} + J_r(φ) δφ with
  // δφ = −Δt L_ω (δb_ω + n_ω), and R(γ Exp(δθ)) f ≈ R(γ) f − R(γ)[f]× δθ.
  const Eigen::Matrix3d F_tt = dq.toRotationMatrix().transpose();
  const Eigen::Matrix3d Jr = rightJacobian(phi);
  const Eigen::Matrix3d F_tbw = -dt * Jr * L_w;  // also G_θnω
  const Eigen::Matrix3d R1_f1x = R1 * skew(f1);
  const Eigen::Matrix3d F_bt = -0.5 * dt * (R0 * skew(f0) + R1_f1x * F_tt);
  const Eigen::Matrix3d F_bba = -0.5 * dt * (R0 + R1) * L_a;  // also G_βna
  const Eigen::Matrix3d F_bbw = -0.5 * dt * R1_f1x * F_tbw;    // also G_βnω
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const double h = 0.5 * dt;

  auto& A = jac->A;
  A.setZero();
  A.block<3, 3>(kIdxAlpha, kIdxAlpha) = I;
  A.block<3, 3>(kIdxAlpha, kIdxBeta) = dt * I;
  A.block<3, 3>(kIdxAlpha, kIdxTheta) = h * F_bt;
  A.block<3, 3>(kIdxBeta, kIdxBeta) = I;
  A.block<3, 3>(kIdxBeta, kIdxTheta) = F_bt;
  A.block<3, 3>(kIdxTheta, kIdxTheta) = F_tt;

  auto& B = jac->B;
  B.block<3, 3>(kIdxAlpha, 0) = h * F_bba;
  B.block<3, 3>(kIdxAlpha, 3) = h * F_bbw;
  B.block<3, 3>(kIdxBeta, 0) = F_bba;
  B.block<3, 3>(kIdxBeta, 3) = F_bbw;
  B.block<3, 3>(kIdxTheta, 0).setZero();  // J_θba = 0 (3.71)
  B.block<3, 3>(kIdxTheta, 3) = F_tbw;

  // The same noise n_a, n_ω acts on both samples of the step (12-D noise vector, B.42).
  jac->G_na.block<3, 3>(kIdxAlpha, 0) = h * F_bba;
  jac->G_na.block<3, 3>(kIdxBeta, 0) = F_bba;
  jac->G_na.block<3, 3>(kIdxTheta, 0).setZero();
  jac->G_nw.block<3, 3>(kIdxAlpha, 0) = h * F_bbw;
  jac->G_nw.block<3, 3>(kIdxBeta, 0) = F_bbw;
  jac->G_nw.block<3, 3>(kIdxTheta, 0) = F_tbw;

  if (!jac->with_intrinsics) return;
  // Intrinsics columns (B.77-B.81), exact for the discrete step like the bias columns: δL_a f
  // enters ā through [â − b̄_a]△ (B.57), and δL_ω moves φ by Δt [ω̂_mid − b̄_ω]□ δl_ω (B.58), which
  // acts like −Δt L_ω δb_ω above (F_θlω = Δt J_r(φ) [ω̂_mid − b̄_ω]□; B.81 is its first order).
  const Eigen::Matrix<double, 3, 6> F_bla =
      (0.5 * dt) *
      (R0 * lowerTriangleOperator(s0.acc - b_a) + R1 * lowerTriangleOperator(s1.acc - b_a));  // (B.79)
  const Eigen::Matrix<double, 3, 9> F_tlw =
      dt * Jr * rowMajorOperator(Eigen::Vector3d(0.5 * (s0.gyro + s1.gyro) - b_w));  // (B.81)
  const Eigen::Matrix<double, 3, 9> F_blw = -0.5 * dt * R1_f1x * F_tlw;              // (B.80)
  auto& B_l = jac->B_l;
  B_l.block<3, 6>(kIdxAlpha, 0) = h * F_bla;  // (B.77)
  B_l.block<3, 9>(kIdxAlpha, 6) = h * F_blw;  // (B.78)
  B_l.block<3, 6>(kIdxBeta, 0) = F_bla;
  B_l.block<3, 9>(kIdxBeta, 6) = F_blw;
  B_l.block<3, 6>(kIdxTheta, 0).setZero();  // J_θla = 0 (B.85)
  B_l.block<3, 9>(kIdxTheta, 6) = F_tlw;
}

ImuSample interpolateImuSample(const ImuSample& a, const ImuSample& b, Timestamp t_ns) {
  if (b.t_ns == a.t_ns) return a;
  const double s = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  ImuSample out;
  out.t_ns = t_ns;
  out.acc = (1.0 - s) * a.acc + s * b.acc;
  out.gyro = (1.0 - s) * a.gyro + s * b.gyro;
  return out;
}

Preintegrator::Preintegrator(const ImuOptions& options, const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_w)
    : options_(options), b_a_(b_a), b_w_(b_w) {
  var_na_ = options.acc_noise_density * options.acc_noise_density;
  var_nw_ = options.gyro_noise_density * options.gyro_noise_density;
  var_ba_ = options.acc_random_walk * options.acc_random_walk;
  var_bw_ = options.gyro_random_walk * options.gyro_random_walk;
  samples_.reserve(64);
}

void Preintegrator::reset(const ImuSample& first, const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_w) {
  b_a_ = b_a;
  b_w_ = b_w;
  start(first);
}

void Preintegrator::start(const ImuSample& first) {
  delta_ = ImuDelta();
  P_.setZero();  // (3.66)
  J_bias_.setZero();
  J_acc_scale_.setZero();
  J_intrinsics_.setZero();
  sum_dt_ = 0.0;
  samples_.clear();
  samples_.push_back(first);
}

Status Preintegrator::addSample(const ImuSample& s) {
  if (samples_.empty()) {
    samples_.push_back(s);
    return Status::Ok();
  }
  const ImuSample& prev = samples_.back();
  if (s.t_ns < prev.t_ns) {
    return Status::Errorf("Preintegrator::addSample: sample at {} ns is older than the previous one ({} ns)",
                          s.t_ns, prev.t_ns);
  }
  if (s.t_ns == prev.t_ns) return Status::Ok();
  const double dt = toSec(s.t_ns - prev.t_ns);
  integrateStep(prev, s, dt);
  samples_.push_back(s);
  return Status::Ok();
}

namespace {
// Products with the sparse blocks of F (B.32): A = [[I, Δt I, A_αθ], [0, I, A_βθ], [0, 0, A_θθ]],
// B = [[B_αa, B_αω], [B_βa, B_βω], [0, B_θω]]; about a third of the dense 9×9 cost.
template <int C>
Eigen::Matrix<double, 9, C> applyA(const MidpointStepJacobians& j, double dt, const Eigen::Matrix<double, 9, C>& X) {
  Eigen::Matrix<double, 9, C> Y;
  const auto Xa = X.template topRows<3>();
  const auto Xb = X.template middleRows<3>(3);
  const auto Xt = X.template bottomRows<3>();
  Y.template topRows<3>().noalias() = Xa + dt * Xb;
  Y.template topRows<3>().noalias() += j.A.block<3, 3>(kIdxAlpha, kIdxTheta) * Xt;
  Y.template middleRows<3>(3) = Xb;
  Y.template middleRows<3>(3).noalias() += j.A.block<3, 3>(kIdxBeta, kIdxTheta) * Xt;
  Y.template bottomRows<3>().noalias() = j.A.block<3, 3>(kIdxTheta, kIdxTheta) * Xt;
  return Y;
}
template <int C>
Eigen::Matrix<double, 9, C> applyB(const MidpointStepJacobians& j, const Eigen::Matrix<double, 6, C>& Z) {
  Eigen::Matrix<double, 9, C> Y;
  const auto Za = Z.template topRows<3>();
  const auto Zw = Z.template bottomRows<3>();
  Y.template topRows<3>().noalias() = j.B.block<3, 3>(kIdxAlpha, 0) * Za;
  Y.template topRows<3>().noalias() += j.B.block<3, 3>(kIdxAlpha, 3) * Zw;
  Y.template middleRows<3>(3).noalias() = j.B.block<3, 3>(kIdxBeta, 0) * Za;
  Y.template middleRows<3>(3).noalias() += j.B.block<3, 3>(kIdxBeta, 3) * Zw;
  Y.template bottomRows<3>().noalias() = j.B.block<3, 3>(kIdxTheta, 3) * Zw;
  return Y;
}
}  // namespace

void Preintegrator::integrateStep(const ImuSample& s0, const ImuSample& s1, double dt) {
  MidpointStepJacobians jac;
  jac.with_intrinsics = options_.intrinsics_jacobians == ImuIntrinsicsEstimation::kFull;
  ImuDelta next;
  midpointStep(delta_, s0, s1, dt, b_a_, b_w_, options_.L_a, options_.L_w, &next, &jac);
  // Accelerometer scale (B.3, diagonal part): with L_a' = (I + diag(s)) L_a the deltas are linear
  // in s (γ does not depend on it), ∂ā/∂s = ½ [R(γ_{k−1}) diag(L_a(â_{k−1} − b̄_a)) +
  // R(γ_k) diag(L_a(â_k − b̄_a))], ∂α_k = ∂α_{k−1} + ∂β_{k−1} Δt + ½ ∂ā Δt², ∂β_k = ∂β_{k−1} + ∂ā Δt.
  if (options_.intrinsics_jacobians == ImuIntrinsicsEstimation::kAccScale) {
    const Eigen::Vector3d a0 = options_.L_a * (s0.acc - b_a_), a1 = options_.L_a * (s1.acc - b_a_);
    const Eigen::Matrix3d dA = 0.5 * (delta_.gamma.toRotationMatrix() * a0.asDiagonal().toDenseMatrix() +
                                      next.gamma.toRotationMatrix() * a1.asDiagonal().toDenseMatrix());
    J_acc_scale_.topRows<3>() += dt * J_acc_scale_.bottomRows<3>() + (0.5 * dt * dt) * dA;
    J_acc_scale_.bottomRows<3>() += dt * dA;
  }
  delta_ = next;
  sum_dt_ += dt;

  // P ← F P F^T + G Q G^T (3.64) with F = [[A, B], [0, I]], blockwise:
  // M = A P_aa + B P_ab^T, N = A P_ab + B P_bb, P_aa' = M A^T + N B^T, P_ab' = N, P_bb' = P_bb.
  const Eigen::Matrix<double, 9, 9> P_aa = P_.topLeftCorner<9, 9>();
  const Eigen::Matrix<double, 9, 6> P_ab = P_.topRightCorner<9, 6>();
  const Eigen::Matrix<double, 6, 6> P_bb = P_.bottomRightCorner<6, 6>();
  const Eigen::Matrix<double, 9, 9> M = applyA<9>(jac, dt, P_aa) + applyB<9>(jac, P_ab.transpose());
  const Eigen::Matrix<double, 9, 6> N = applyA<6>(jac, dt, P_ab) + applyB<6>(jac, P_bb);
  Eigen::Matrix<double, 9, 9> P_aa_new = (applyA<9>(jac, dt, M.transpose()) + applyB<9>(jac, N.transpose())).transpose();
  // Discrete noise: the continuous densities σ² [unit²/Hz] become per-step variances σ²/Δt,
  // because G_k = Δt G_c (3.61) and a white process of density σ² integrated over Δt has variance
  // σ² Δt = Δt² (σ²/Δt). Hence G Q_d G^T = Δt G_c Q_c G_c^T (3.65 with Q_d = Q_c / Δt).
  // G_na = [½Δt F_a; F_a; 0], G_nω = [½Δt F_w; F_w; F_t] (B.43-B.47), so G G^T is built from 3×3 products.
  const double inv_dt = 1.0 / dt;
  const double h = 0.5 * dt;
  const auto F_a = jac.G_na.block<3, 3>(kIdxBeta, 0);
  const auto F_w = jac.G_nw.block<3, 3>(kIdxBeta, 0);
  const auto F_t = jac.G_nw.block<3, 3>(kIdxTheta, 0);
  const Eigen::Matrix3d Q_bb = (var_na_ * inv_dt) * (F_a * F_a.transpose()) + (var_nw_ * inv_dt) * (F_w * F_w.transpose());
  const Eigen::Matrix3d Q_bt = (var_nw_ * inv_dt) * (F_w * F_t.transpose());
  const Eigen::Matrix3d Q_tt = (var_nw_ * inv_dt) * (F_t * F_t.transpose());
  P_aa_new.block<3, 3>(kIdxAlpha, kIdxAlpha) += (h * h) * Q_bb;
  P_aa_new.block<3, 3>(kIdxAlpha, kIdxBeta) += h * Q_bb;
  P_aa_new.block<3, 3>(kIdxBeta, kIdxAlpha) += h * Q_bb.transpose();
  P_aa_new.block<3, 3>(kIdxAlpha, kIdxTheta) += h * Q_bt;
  P_aa_new.block<3, 3>(kIdxTheta, kIdxAlpha) += h * Q_bt.transpose();
  P_aa_new.block<3, 3>(kIdxBeta, kIdxBeta) += Q_bb;
  P_aa_new.block<3, 3>(kIdxBeta, kIdxTheta) += Q_bt;
  P_aa_new.block<3, 3>(kIdxTheta, kIdxBeta) += Q_bt.transpose();
  P_aa_new.block<3, 3>(kIdxTheta, kIdxTheta) += Q_tt;
  P_.topLeftCorner<9, 9>() = 0.5 * (P_aa_new + P_aa_new.transpose());
  P_.topRightCorner<9, 6>() = N;
  P_.bottomLeftCorner<6, 9>() = N.transpose();
  // Bias rows: G_b = Δt I, so the bias random walk adds σ_b² Δt per step (3.17)-(3.18).
  P_.block<3, 3>(kIdxBa, kIdxBa).diagonal().array() += var_ba_ * dt;
  P_.block<3, 3>(kIdxBw, kIdxBw).diagonal().array() += var_bw_ * dt;

  // J ← F J (3.63); the bias columns of J are [J_b; I], so J_b ← A J_b + B, and likewise the
  // intrinsics columns (B.76, B.82): J_l ← A J_l + B_l.
  J_bias_ = applyA<6>(jac, dt, J_bias_) + jac.B;
  if (jac.with_intrinsics) J_intrinsics_ = applyA<kImuIntrinsicsDim>(jac, dt, J_intrinsics_) + jac.B_l;
}

Result<Preintegrator> Preintegrator::fromBuffer(const ImuOptions& options, const std::vector<ImuSample>& buffer,
                                                Timestamp t0_ns, Timestamp t1_ns, const Eigen::Vector3d& b_a,
                                                const Eigen::Vector3d& b_w) {
  if (t1_ns <= t0_ns) {
    return Status::Errorf("Preintegrator::fromBuffer: empty interval [{}, {}] ns", t0_ns, t1_ns);
  }
  if (buffer.size() < 2 || buffer.front().t_ns > t0_ns || buffer.back().t_ns < t1_ns) {
    return Status::Errorf("Preintegrator::fromBuffer: IMU buffer [{}, {}] ns does not cover [{}, {}] ns",
                          buffer.empty() ? 0 : buffer.front().t_ns, buffer.empty() ? 0 : buffer.back().t_ns,
                          t0_ns, t1_ns);
  }
  auto by_time = [](const ImuSample& s, Timestamp t) { return s.t_ns < t; };
  // First sample with t >= t0.
  auto it = std::lower_bound(buffer.begin(), buffer.end(), t0_ns, by_time);
  Preintegrator pre(options, b_a, b_w);
  if (it->t_ns == t0_ns) {
    pre.start(*it);
  } else {
    pre.start(interpolateImuSample(*(it - 1), *it, t0_ns));  // it > begin since front <= t0
  }
  for (; it != buffer.end() && it->t_ns < t1_ns; ++it) {
    if (it->t_ns <= t0_ns) continue;
    Status st = pre.addSample(*it);
    if (!st.ok()) return st;
  }
  // `it` is the first sample with t >= t1 (exists because back >= t1).
  const ImuSample end = (it->t_ns == t1_ns) ? *it : interpolateImuSample(*(it - 1), *it, t1_ns);
  Status st = pre.addSample(end);
  if (!st.ok()) return st;
  return pre;
}

void Preintegrator::repropagate(const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_w) {
  b_a_ = b_a;
  b_w_ = b_w;
  delta_ = ImuDelta();
  P_.setZero();
  J_bias_.setZero();
  J_acc_scale_.setZero();
  J_intrinsics_.setZero();
  sum_dt_ = 0.0;
  for (size_t k = 1; k < samples_.size(); ++k) {
    integrateStep(samples_[k - 1], samples_[k], toSec(samples_[k].t_ns - samples_[k - 1].t_ns));
  }
}

void Preintegrator::repropagate(const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_w,
                                const Eigen::Matrix3d& L_a, const Eigen::Matrix3d& L_w) {
  options_.L_a = L_a;
  options_.L_w = L_w;
  repropagate(b_a, b_w);
}

void Preintegrator::setIntrinsicsJacobians(ImuIntrinsicsEstimation which) {
  if (which == options_.intrinsics_jacobians) return;
  options_.intrinsics_jacobians = which;
  repropagate(b_a_, b_w_);
}

bool Preintegrator::needsRepropagation(const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_w) const {
  return (b_a - b_a_).norm() > options_.repropagate_acc_bias_threshold ||
         (b_w - b_w_).norm() > options_.repropagate_gyro_bias_threshold;
}

bool Preintegrator::needsRepropagation(const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_w,
                                       const Eigen::Matrix3d& L_a, const Eigen::Matrix3d& L_w) const {
  const double moved =
      std::max((L_a - options_.L_a).cwiseAbs().maxCoeff(), (L_w - options_.L_w).cwiseAbs().maxCoeff());
  return needsRepropagation(b_a, b_w) || moved > options_.repropagate_intrinsics_threshold;
}

bool Preintegrator::repropagateIfNeeded(const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_w) {
  if (!needsRepropagation(b_a, b_w)) return false;
  repropagate(b_a, b_w);
  return true;
}

bool Preintegrator::repropagateIfNeeded(const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_w,
                                        const Eigen::Matrix3d& L_a, const Eigen::Matrix3d& L_w) {
  if (!needsRepropagation(b_a, b_w, L_a, L_w)) return false;
  repropagate(b_a, b_w, L_a, L_w);
  return true;
}

ImuDelta Preintegrator::corrected(const Eigen::Vector3d& b_a, const Eigen::Vector3d& b_w) const {
  const Eigen::Vector3d dba = b_a - b_a_;  // (3.72)
  const Eigen::Vector3d dbw = b_w - b_w_;  // (3.73)
  ImuDelta d;
  d.alpha = delta_.alpha + J_alpha_ba() * dba + J_alpha_bw() * dbw;  // (3.77)
  d.beta = delta_.beta + J_beta_ba() * dba + J_beta_bw() * dbw;      // (3.78)
  d.gamma = (delta_.gamma * expQuat(Eigen::Vector3d(J_theta_bw() * dbw))).normalized();  // (3.79)
  return d;
}

}  // namespace msvio
