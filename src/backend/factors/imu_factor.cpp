#include "msvio/backend/factors/imu_factor.h"

#include <Eigen/Cholesky>

#include "msvio/backend/manifold.h"
#include "msvio/core/so3.h"

namespace msvio {

Result<std::unique_ptr<ImuFactor>> ImuFactor::create(const Preintegrator& pre, const Eigen::Vector3d& g_w,
                                                     ImuIntrinsicsEstimation intrinsics,
                                                     const ImuIntrinsicsVector& linearization_correction) {
  if (pre.numSteps() < 1 || !(pre.deltaT() > 0.0)) {
    return Status::Error("ImuFactor::create: preintegration has no samples");
  }
  Eigen::LLT<Matrix15d> llt(pre.covariance());
  if (llt.info() != Eigen::Success) {
    return Status::Error("ImuFactor::create: preintegration covariance is not positive definite");
  }
  if (intrinsics != ImuIntrinsicsEstimation::kNone && pre.intrinsicsJacobians() != intrinsics) {
    return Status::Errorf("ImuFactor::create: the model estimates the IMU intrinsics '{}' but the "
                          "preintegration propagated the Jacobian of '{}' (ImuOptions::intrinsics_jacobians)",
                          enumName(intrinsics), enumName(pre.intrinsicsJacobians()));
  }
  std::unique_ptr<ImuFactor> f(new ImuFactor());
  f->delta_ = pre.delta();
  f->J_bias_ = pre.biasJacobian();
  f->intrinsics_ = intrinsics;
  f->set_num_residuals(15);
  *f->mutable_parameter_block_sizes() = {7, 9, 7, 9};
  if (intrinsics == ImuIntrinsicsEstimation::kAccScale) {
    f->J_scale_ = pre.accScaleJacobian();
    f->mutable_parameter_block_sizes()->push_back(3);
  } else if (intrinsics == ImuIntrinsicsEstimation::kFull) {
    f->J_intrinsics_ = pre.intrinsicsJacobian();
    f->x_lin_ = linearization_correction;
    f->mutable_parameter_block_sizes()->push_back(kImuIntrinsicsDim);
  }
  f->b_a_lin_ = pre.linearizationAccBias();
  f->b_w_lin_ = pre.linearizationGyroBias();
  f->g_w_ = g_w;
  f->dt_ = pre.deltaT();
  // S = L^-1 with P = L L^T, so that S^T S = P^-1.
  f->sqrt_info_ = llt.matrixL().solve(Matrix15d::Identity());
  if (!f->sqrt_info_.allFinite()) {
    return Status::Error("ImuFactor::create: preintegration covariance is numerically singular");
  }
  return f;
}

namespace {
struct Blocks {
  Eigen::Map<const Eigen::Vector3d> p_i, v_i, ba_i, bw_i, p_j, v_j, ba_j, bw_j;
  Eigen::Map<const Eigen::Quaterniond> q_i, q_j;
  explicit Blocks(double const* const* x)
      : p_i(x[0]), v_i(x[1]), ba_i(x[1] + 3), bw_i(x[1] + 6), p_j(x[2]), v_j(x[3]), ba_j(x[3] + 3),
        bw_j(x[3] + 6), q_i(x[0] + 3), q_j(x[2] + 3) {}
};
}  // namespace

Eigen::Matrix<double, 15, 1> ImuFactor::unweightedResidual(double const* const* parameters) const {
  Eigen::Matrix<double, 15, 1> r;
  Evaluate(parameters, r.data(), nullptr);
  return Eigen::Matrix<double, 15, 1>(sqrt_info_.triangularView<Eigen::Lower>().solve(r));
}

bool ImuFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const Blocks x(parameters);
  const double T = dt_;
  const Eigen::Vector3d dba = x.ba_i - b_a_lin_;  // (3.72)
  const Eigen::Vector3d dbw = x.bw_i - b_w_lin_;  // (3.73)
  const auto J_aba = J_bias_.block<3, 3>(kIdxAlpha, 0), J_abw = J_bias_.block<3, 3>(kIdxAlpha, 3);
  const auto J_bba = J_bias_.block<3, 3>(kIdxBeta, 0), J_bbw = J_bias_.block<3, 3>(kIdxBeta, 3);
  const auto J_tbw = J_bias_.block<3, 3>(kIdxTheta, 3);
  Eigen::Vector3d alpha_c = delta_.alpha + J_aba * dba + J_abw * dbw;  // (3.77)
  Eigen::Vector3d beta_c = delta_.beta + J_bba * dba + J_bbw * dbw;    // (3.78)
  Eigen::Vector3d phi_b = J_tbw * dbw;
  if (intrinsics_ == ImuIntrinsicsEstimation::kAccScale) {  // B.3: L_a' = (I + diag(s)) L_a
    const Eigen::Map<const Eigen::Vector3d> s(parameters[4]);
    alpha_c.noalias() += J_scale_.topRows<3>() * s;
    beta_c.noalias() += J_scale_.bottomRows<3>() * s;
  } else if (intrinsics_ == ImuIntrinsicsEstimation::kFull) {
    const ImuIntrinsicsVector dl =
        Eigen::Map<const ImuIntrinsicsVector>(parameters[4]) - x_lin_;  // (B.86-B.87)
    alpha_c.noalias() += J_intrinsics_.topRows<3>() * dl;               // (B.88)
    beta_c.noalias() += J_intrinsics_.middleRows<3>(3) * dl;            // (B.89)
    phi_b.noalias() += J_intrinsics_.bottomRows<3>() * dl;              // (B.90)
  }
  const Eigen::Quaterniond gamma_c = delta_.gamma * expQuat(phi_b);  // (3.79), (B.90)

  const Eigen::Quaterniond q_i = x.q_i.normalized(), q_j = x.q_j.normalized();
  const Eigen::Matrix3d R_i = q_i.toRotationMatrix(), R_j = q_j.toRotationMatrix();
  const Eigen::Matrix3d Rt_i = R_i.transpose();
  const Eigen::Vector3d dp = x.p_j - x.p_i - x.v_i * T - 0.5 * g_w_ * T * T;  // (3.103)
  const Eigen::Vector3d dv = x.v_j - x.v_i - g_w_ * T;
  const Eigen::Vector3d Rdp = Rt_i * dp, Rdv = Rt_i * dv;
  const Eigen::Quaterniond e_q = gamma_c.conjugate() * q_i.conjugate() * q_j;

  Eigen::Matrix<double, 15, 1> r;
  r.segment<3>(0) = Rdp - alpha_c;                // (3.82)
  r.segment<3>(3) = Rdv - beta_c;                 // (3.83)
  r.segment<3>(6) = logQuat(e_q);                 // (3.84)
  r.segment<3>(9) = x.ba_j - x.ba_i;              // (3.85)
  r.segment<3>(12) = x.bw_j - x.bw_i;             // (3.86), corrected
  Eigen::Map<Eigen::Matrix<double, 15, 1>> r_out(residuals);
  r_out.noalias() = sqrt_info_.triangularView<Eigen::Lower>() * r;
  if (jacobians == nullptr) return true;

  const Eigen::Vector3d r_theta = r.segment<3>(6);
  const Eigen::Matrix3d Jr_inv = rightJacobianInverse(r_theta);
  const Eigen::Matrix3d RjT_Ri = R_j.transpose() * R_i;
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();

  if (jacobians[0] != nullptr) {  // pose_i: [δp_i, δθ_i]
    Eigen::Matrix<double, 15, 6> Jt = Eigen::Matrix<double, 15, 6>::Zero();
    Jt.block<3, 3>(0, 0) = -Rt_i;           // (3.89)
    Jt.block<3, 3>(0, 3) = skew(Rdp);       // (3.110)
    Jt.block<3, 3>(3, 3) = skew(Rdv);       // (3.111)
    Jt.block<3, 3>(6, 3) = -Jr_inv * RjT_Ri;  // (3.128), exact
    const Eigen::Matrix<double, 15, 6> Jw = sqrt_info_.triangularView<Eigen::Lower>() * Jt;
    Eigen::Map<Eigen::Matrix<double, 15, 7, Eigen::RowMajor>> J(jacobians[0]);
    J.leftCols<3>() = Jw.leftCols<3>();
    ambientFromTangent<15>(Jw.rightCols<3>(), q_i, J.rightCols<4>());
  }
  if (jacobians[1] != nullptr) {  // speed_bias_i: [v_i, b_a,i, b_ω,i]
    Eigen::Matrix<double, 15, 9> Jt = Eigen::Matrix<double, 15, 9>::Zero();
    Jt.block<3, 3>(0, 0) = -T * Rt_i;  // (3.90)
    Jt.block<3, 3>(0, 3) = -J_aba;     // (3.91)
    Jt.block<3, 3>(0, 6) = -J_abw;     // (3.92)
    Jt.block<3, 3>(3, 0) = -Rt_i;      // (3.94)
    Jt.block<3, 3>(3, 3) = -J_bba;     // (3.95)
    Jt.block<3, 3>(3, 6) = -J_bbw;     // (3.96)
    // (3.129), exact: r_θ = Log(Exp(−φ_b) M), M = γ̄^T R_i^T R_j.
    Jt.block<3, 3>(6, 6) = dThetaDPhi(Jr_inv, RjT_Ri, phi_b) * J_tbw;
    Jt.block<3, 3>(9, 3) = -I;   // (3.98)
    Jt.block<3, 3>(12, 6) = -I;  // (3.100)
    Eigen::Map<Eigen::Matrix<double, 15, 9, Eigen::RowMajor>> J(jacobians[1]);
    J.noalias() = sqrt_info_.triangularView<Eigen::Lower>() * Jt;
  }
  if (jacobians[2] != nullptr) {  // pose_j
    Eigen::Matrix<double, 15, 6> Jt = Eigen::Matrix<double, 15, 6>::Zero();
    Jt.block<3, 3>(0, 0) = Rt_i;     // (3.93)
    Jt.block<3, 3>(6, 3) = Jr_inv;   // (3.130), exact
    const Eigen::Matrix<double, 15, 6> Jw = sqrt_info_.triangularView<Eigen::Lower>() * Jt;
    Eigen::Map<Eigen::Matrix<double, 15, 7, Eigen::RowMajor>> J(jacobians[2]);
    J.leftCols<3>() = Jw.leftCols<3>();
    ambientFromTangent<15>(Jw.rightCols<3>(), q_j, J.rightCols<4>());
  }
  if (jacobians[3] != nullptr) {  // speed_bias_j
    Eigen::Matrix<double, 15, 9> Jt = Eigen::Matrix<double, 15, 9>::Zero();
    Jt.block<3, 3>(3, 0) = Rt_i;  // (3.97)
    Jt.block<3, 3>(9, 3) = I;     // (3.99)
    Jt.block<3, 3>(12, 6) = I;    // (3.101)
    Eigen::Map<Eigen::Matrix<double, 15, 9, Eigen::RowMajor>> J(jacobians[3]);
    J.noalias() = sqrt_info_.triangularView<Eigen::Lower>() * Jt;
  }
  if (intrinsics_ == ImuIntrinsicsEstimation::kAccScale &&
      jacobians[4] != nullptr) {  // accelerometer scale s
    Eigen::Matrix<double, 15, 3> Jt = Eigen::Matrix<double, 15, 3>::Zero();
    Jt.topRows<6>() = -J_scale_;
    Eigen::Map<Eigen::Matrix<double, 15, 3, Eigen::RowMajor>> J(jacobians[4]);
    J.noalias() = sqrt_info_.triangularView<Eigen::Lower>() * Jt;
  }
  if (intrinsics_ == ImuIntrinsicsEstimation::kFull && jacobians[4] != nullptr) {  // [δl_a δl_ω]
    Eigen::Matrix<double, 15, kImuIntrinsicsDim> Jt = Eigen::Matrix<double, 15, kImuIntrinsicsDim>::Zero();
    Jt.topRows<6>() = -J_intrinsics_.topRows<6>();                                            // (B.93-B.96)
    Jt.middleRows<3>(6) = dThetaDPhi(Jr_inv, RjT_Ri, phi_b) * J_intrinsics_.bottomRows<3>();  // (B.97), exact
    Eigen::Map<Eigen::Matrix<double, 15, kImuIntrinsicsDim, Eigen::RowMajor>> J(jacobians[4]);
    J.noalias() = sqrt_info_.triangularView<Eigen::Lower>() * Jt;
  }
  return true;
}

Eigen::Matrix3d ImuFactor::dThetaDPhi(const Eigen::Matrix3d& Jr_inv, const Eigen::Matrix3d& RjT_Ri,
                                      const Eigen::Vector3d& phi) const {
  // r_θ = Log(Exp(−φ) M), M = γ̄^T R_i^T R_j: ∂r_θ/∂φ = −J_r⁻¹(r_θ) M^T J_r(−φ).
  const Eigen::Matrix3d M_T = RjT_Ri * delta_.gamma.toRotationMatrix();
  return -Jr_inv * M_T * rightJacobian(Eigen::Vector3d(-phi));
}

}  // namespace msvio
