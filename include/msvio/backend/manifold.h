#pragma once
/// @file Right-perturbation manifolds for Ceres (thesis 3.5.3, C.5, C.24).
///
/// Storage: a quaternion block is 4 doubles in Eigen order [x, y, z, w], so that
/// Eigen::Map<Eigen::Quaterniond> reads it directly; a pose block is 7 doubles [p_x p_y p_z | q_x q_y q_z q_w].
///
///   Plus(q, δθ)  = q ⊗ Exp(δθ)                 (C.24; Ceres' own quaternion manifolds perturb on the left)
///   Minus(y, x)  = Log(x^-1 ⊗ y)               (3.209)
///   pose:  Plus([p, q], [δp, δθ]) = [p + δp, q ⊗ Exp(δθ)]
///
/// PlusJacobian at δ = 0 is P(q) = ½ [w I + [v]×; −v^T] (4×3, rows x, y, z, w). Its columns are
/// orthogonal with P^T P = I/4, so P^+ = 4 P^T. Factors in this module compute the 3-column
/// tangent Jacobian J_t analytically and report the ambient Jacobian J_a = J_t · 4 P^T; Ceres then
/// forms J_a · P = J_t exactly (see ambientFromTangent()).

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <ceres/manifold.h>

#include "msvio/core/so3.h"

namespace msvio {

/// P(q) = d(q ⊗ Exp(δθ))/dδθ at δθ = 0, 4×3, rows in storage order [x, y, z, w].
inline Eigen::Matrix<double, 4, 3> quaternionPlusJacobian(const Eigen::Quaterniond& q) {
  Eigen::Matrix<double, 4, 3> P;
  P.topRows<3>() = 0.5 * (q.w() * Eigen::Matrix3d::Identity() + skew(q.vec()));
  P.row(3) = -0.5 * q.vec().transpose();
  return P;
}

/// Writes the ambient Jacobian J_a = J_t · 4 P(q)^T (rows × 4, row-major as Ceres expects) from a
/// tangent Jacobian J_t (rows × 3), so that J_a · P(q) = J_t.
template <int Rows, typename DerivedT>
void ambientFromTangent(const Eigen::MatrixBase<DerivedT>& J_t, const Eigen::Quaterniond& q,
                        Eigen::Ref<Eigen::Matrix<double, Rows, 4, Eigen::RowMajor>> J_a) {
  J_a.noalias() = J_t * (4.0 * quaternionPlusJacobian(q).transpose());
}

/// Log(q) for the manifold Minus without the shortest-path flip, so that Plus(x, Minus(y, x)) = y
/// exactly, even for y on the other hemisphere (angle up to 2π).
inline Eigen::Vector3d quaternionMinusLog(const Eigen::Quaterniond& d) {
  const double n = d.vec().norm();
  if (n < 1e-10) {
    // Near identity (w > 0): first order. Near −identity the direction is undefined; use the flip.
    return d.w() >= 0.0 ? Eigen::Vector3d(2.0 * d.vec() / d.w()) : Eigen::Vector3d(-2.0 * d.vec() / (-d.w()));
  }
  return (2.0 * std::atan2(n, d.w()) / n) * d.vec();
}

/// Unit quaternion with right perturbation, 4 ambient [x y z w] → 3 tangent.
class QuaternionManifold : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 4; }
  int TangentSize() const override { return 3; }

  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    Eigen::Map<const Eigen::Quaterniond> q(x);
    Eigen::Map<Eigen::Quaterniond> out(x_plus_delta);
    out = (q * expQuat(Eigen::Map<const Eigen::Vector3d>(delta))).normalized();
    return true;
  }
  bool PlusJacobian(const double* x, double* jacobian) const override {
    Eigen::Map<Eigen::Matrix<double, 4, 3, Eigen::RowMajor>> J(jacobian);
    J = quaternionPlusJacobian(Eigen::Quaterniond(x[3], x[0], x[1], x[2]));
    return true;
  }
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    Eigen::Map<const Eigen::Quaterniond> qy(y), qx(x);
    Eigen::Map<Eigen::Vector3d> out(y_minus_x);
    out = quaternionMinusLog(qx.conjugate() * qy);
    return true;
  }
  bool MinusJacobian(const double* x, double* jacobian) const override {
    // d Log(x^-1 ⊗ y)/dy at y = x equals the pseudo-inverse 4 P^T of the PlusJacobian.
    Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>> J(jacobian);
    J = 4.0 * quaternionPlusJacobian(Eigen::Quaterniond(x[3], x[0], x[1], x[2])).transpose();
    return true;
  }
};

/// Pose [p (3), q (4, x y z w)] with additive position and right-perturbation rotation, 7 → 6.
class PoseManifold : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 7; }
  int TangentSize() const override { return 6; }

  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    for (int i = 0; i < 3; ++i) x_plus_delta[i] = x[i] + delta[i];
    return rot_.Plus(x + 3, delta + 3, x_plus_delta + 3);
  }
  bool PlusJacobian(const double* x, double* jacobian) const override {
    Eigen::Map<Eigen::Matrix<double, 7, 6, Eigen::RowMajor>> J(jacobian);
    J.setZero();
    J.topLeftCorner<3, 3>().setIdentity();
    J.bottomRightCorner<4, 3>() = quaternionPlusJacobian(Eigen::Quaterniond(x[6], x[3], x[4], x[5]));
    return true;
  }
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    for (int i = 0; i < 3; ++i) y_minus_x[i] = y[i] - x[i];
    return rot_.Minus(y + 3, x + 3, y_minus_x + 3);
  }
  bool MinusJacobian(const double* x, double* jacobian) const override {
    Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> J(jacobian);
    J.setZero();
    J.topLeftCorner<3, 3>().setIdentity();
    J.bottomRightCorner<3, 4>() =
        4.0 * quaternionPlusJacobian(Eigen::Quaterniond(x[6], x[3], x[4], x[5])).transpose();
    return true;
  }

 private:
  QuaternionManifold rot_;
};

}  // namespace msvio
