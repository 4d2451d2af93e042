#pragma once
/// @file SO(3) helpers (thesis Appendix A), Eigen only and templated on the scalar so that
/// Ceres Jets pass through them. Conventions: Hamilton quaternions, right perturbations
/// q ⊞ δθ = q ⊗ Exp(δθ) (thesis 3.5.3, C.24).

#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace msvio {

template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
template <typename T>
using Mat3 = Eigen::Matrix<T, 3, 3>;

/// Cross-product (hat) operator [v]x (A.1).
template <typename Derived>
Mat3<typename Derived::Scalar> skew(const Eigen::MatrixBase<Derived>& v) {
  using T = typename Derived::Scalar;
  Mat3<T> m;
  m << T(0), -v(2), v(1), v(2), T(0), -v(0), -v(1), v(0), T(0);
  return m;
}

/// Vee operator, the inverse of skew() (A.1).
template <typename Derived>
Vec3<typename Derived::Scalar> vee(const Eigen::MatrixBase<Derived>& m) {
  return Vec3<typename Derived::Scalar>(m(2, 1), m(0, 2), m(1, 0));
}

/// Exponential map R = Exp(φ) (A.2.1, Rodrigues).
template <typename Derived>
Mat3<typename Derived::Scalar> expSO3(const Eigen::MatrixBase<Derived>& phi) {
  using T = typename Derived::Scalar;
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T theta_sq = phi.squaredNorm();
  const Mat3<T> K = skew(phi);
  if (theta_sq < T(1e-10)) {
    // Second-order Taylor expansion keeps the result orthogonal to O(θ^3).
    return Mat3<T>::Identity() + K + T(0.5) * K * K;
  }
  const T theta = sqrt(theta_sq);
  return Mat3<T>::Identity() + (sin(theta) / theta) * K + ((T(1) - cos(theta)) / theta_sq) * K * K;
}

/// Exponential map to a unit quaternion q = Exp(φ) (A.3.1).
template <typename Derived>
Eigen::Quaternion<typename Derived::Scalar> expQuat(const Eigen::MatrixBase<Derived>& phi) {
  using T = typename Derived::Scalar;
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T theta_sq = phi.squaredNorm();
  if (theta_sq < T(1e-10)) {
    Eigen::Quaternion<T> q(T(1), T(0.5) * phi(0), T(0.5) * phi(1), T(0.5) * phi(2));
    return q.normalized();
  }
  const T theta = sqrt(theta_sq);
  const T s = sin(T(0.5) * theta) / theta;
  return Eigen::Quaternion<T>(cos(T(0.5) * theta), s * phi(0), s * phi(1), s * phi(2));
}

/// Logarithmic map φ = Log(q), |φ| ≤ π (A.3). Uses atan2 for accuracy near 0 and π.
template <typename T>
Vec3<T> logQuat(const Eigen::Quaternion<T>& q_in) {
  using std::atan2;
  using std::sqrt;
  Eigen::Quaternion<T> q = q_in;
  if (q.w() < T(0)) q.coeffs() = -q.coeffs();  // shortest rotation
  const Vec3<T> v = q.vec();
  const T n_sq = v.squaredNorm();
  if (n_sq < T(1e-20)) {
    return T(2) * v / q.w();
  }
  const T n = sqrt(n_sq);
  return (T(2) * atan2(n, q.w()) / n) * v;
}

/// Logarithmic map φ = Log(R) (A.2.2), via the quaternion for numerical robustness.
template <typename Derived>
Vec3<typename Derived::Scalar> logSO3(const Eigen::MatrixBase<Derived>& R) {
  using T = typename Derived::Scalar;
  const Mat3<T> Rm = R;
  return logQuat(Eigen::Quaternion<T>(Rm));
}

/// Right Jacobian of SO(3): Exp(φ + δ) ≈ Exp(φ) Exp(J_r(φ) δ) (A.6).
template <typename Derived>
Mat3<typename Derived::Scalar> rightJacobian(const Eigen::MatrixBase<Derived>& phi) {
  using T = typename Derived::Scalar;
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T theta_sq = phi.squaredNorm();
  const Mat3<T> K = skew(phi);
  if (theta_sq < T(1e-10)) {
    return Mat3<T>::Identity() - T(0.5) * K + K * K / T(6);
  }
  const T theta = sqrt(theta_sq);
  return Mat3<T>::Identity() - ((T(1) - cos(theta)) / theta_sq) * K +
         ((theta - sin(theta)) / (theta_sq * theta)) * K * K;
}

/// Inverse of the right Jacobian of SO(3) (A.6).
template <typename Derived>
Mat3<typename Derived::Scalar> rightJacobianInverse(const Eigen::MatrixBase<Derived>& phi) {
  using T = typename Derived::Scalar;
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T theta_sq = phi.squaredNorm();
  const Mat3<T> K = skew(phi);
  if (theta_sq < T(1e-10)) {
    return Mat3<T>::Identity() + T(0.5) * K + K * K / T(12);
  }
  const T theta = sqrt(theta_sq);
  return Mat3<T>::Identity() + T(0.5) * K +
         (T(1) / theta_sq - (T(1) + cos(theta)) / (T(2) * theta * sin(theta))) * K * K;
}

/// Left Jacobian J_l(φ) = J_r(-φ).
template <typename Derived>
Mat3<typename Derived::Scalar> leftJacobian(const Eigen::MatrixBase<Derived>& phi) {
  return rightJacobian(-phi);
}

/// Quaternion left- and right-multiplication matrices: q ⊗ p = L(q) p_vec4 = R(p) q_vec4,
/// with the vector ordered [w, x, y, z] (A.3).
template <typename T>
Eigen::Matrix<T, 4, 4> quatLeftMatrix(const Eigen::Quaternion<T>& q) {
  Eigen::Matrix<T, 4, 4> m;
  m(0, 0) = q.w();
  m.template block<1, 3>(0, 1) = -q.vec().transpose();
  m.template block<3, 1>(1, 0) = q.vec();
  m.template block<3, 3>(1, 1) = q.w() * Mat3<T>::Identity() + skew(q.vec());
  return m;
}
template <typename T>
Eigen::Matrix<T, 4, 4> quatRightMatrix(const Eigen::Quaternion<T>& q) {
  Eigen::Matrix<T, 4, 4> m;
  m(0, 0) = q.w();
  m.template block<1, 3>(0, 1) = -q.vec().transpose();
  m.template block<3, 1>(1, 0) = q.vec();
  m.template block<3, 3>(1, 1) = q.w() * Mat3<T>::Identity() - skew(q.vec());
  return m;
}

/// Yaw (rotation about world z) of a rotation, ZYX Euler convention (A.4) [rad].
template <typename Derived>
typename Derived::Scalar yawOf(const Eigen::MatrixBase<Derived>& R) {
  using std::atan2;
  return atan2(R(1, 0), R(0, 0));
}

/// Heading of a world-frame rotation N about the world vertical: the ψ whose Rz(ψ) is nearest N,
/// argmax_ψ tr(Rz(ψ)ᵀ N) = atan2(N_10 − N_01, N_00 + N_11) [rad]. For N = R R_0ᵀ (R = N R_0) it
/// is the turn about e_z from R_0 to R for any attitude — unlike yawOf(R) − yawOf(R_0), which
/// mixes tilt in when the body is far from level (EuRoC's x-up IMU).
template <typename Derived>
typename Derived::Scalar headingOf(const Eigen::MatrixBase<Derived>& N) {
  using std::atan2;
  return atan2(N(1, 0) - N(0, 1), N(0, 0) + N(1, 1));
}

/// Rotation about z by yaw [rad].
template <typename T>
Mat3<T> rotZ(const T& yaw) {
  using std::cos;
  using std::sin;
  Mat3<T> R;
  R << cos(yaw), -sin(yaw), T(0), sin(yaw), cos(yaw), T(0), T(0), T(0), T(1);
  return R;
}

/// Wraps an angle to (-π, π] [rad].
inline double wrapAngle(double a) {
  a = std::fmod(a + M_PI, 2.0 * M_PI);
  if (a <= 0.0) a += 2.0 * M_PI;
  return a - M_PI;
}

/// Rotation that maps gravity direction g (any frame) to world -z, with zero yaw.
inline Eigen::Matrix3d levelRotationFromGravity(const Eigen::Vector3d& g_b) {
  // Rotation R_wb with R_wb * (-g_b/|g|) = e_z, then yaw removed (3.7.4).
  const Eigen::Vector3d up_b = -g_b.normalized();
  Eigen::Matrix3d R = Eigen::Quaterniond::FromTwoVectors(up_b, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return rotZ(-yawOf(R)) * R;
}

}  // namespace msvio
