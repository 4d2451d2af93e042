#pragma once
/// @file The IMU intrinsics as vectors (thesis App. B.3, B.50-B.58) and their online estimate.
///
/// L_a (lower triangular, 3.10) and L_ω (full) enter the measurement model as L_a (â − b_a) and
/// L_ω (ω̂ − b_ω) (3.11-3.12). Vectorized in row-major order,
///   l_a = [L_xx L_yx L_yy L_zx L_zy L_zz]ᵀ ∈ R⁶                (B.50)
///   l_ω = [L_xx L_xy L_xz L_yx L_yy L_yz L_zx L_zy L_zz]ᵀ ∈ R⁹  (B.51; the thesis' second
///                                                              "L_yz" is L_zy)
/// so that a change of either times a vector a is linear in the change of the vector:
///   δL_a a = [a]△ δl_a (B.57),   δL_ω a = [a]□ δl_ω (B.58).
/// The window estimates x = [δl_a; δl_ω] ∈ R¹⁵, a correction of the configured (nominal)
/// intrinsics: L_a = L̄_a + δL_a, L_ω = L̄_ω + δL_ω (B.52-B.53).
/// Eigen only, templated on the scalar (Ceres Jets pass through).

#include <array>

#include <Eigen/Core>

#include "msvio/core/params.h"

namespace msvio {

constexpr int kAccIntrinsicsDim = 6;   ///< entries of l_a (B.50)
constexpr int kGyroIntrinsicsDim = 9;  ///< entries of l_ω (B.51)
constexpr int kImuIntrinsicsDim = kAccIntrinsicsDim + kGyroIntrinsicsDim;

using ImuIntrinsicsVector = Eigen::Matrix<double, kImuIntrinsicsDim, 1>;

/// Which IMU intrinsics the window estimates (App. B.3), as one global block on every IMU factor.
enum class ImuIntrinsicsEstimation {
  kNone,      ///< imu.L_a, imu.L_w are held fixed
  kAccScale,  ///< the accelerometer's per-axis scale s: L_a' = (I + diag(s)) L_a (3 values)
  kFull,      ///< l_a (6) and l_ω (9) of B.50-B.51, as corrections of imu.L_a, imu.L_w (15 values)
};
constexpr std::array<EnumName<ImuIntrinsicsEstimation>, 3> enumNames(ImuIntrinsicsEstimation) {
  return {{{ImuIntrinsicsEstimation::kNone, "none"},
           {ImuIntrinsicsEstimation::kAccScale, "acc_scale"},
           {ImuIntrinsicsEstimation::kFull, "full"}}};
}

/// The entries of l_a and l_ω by row and column (file columns, JSON keys).
inline constexpr const char* kAccIntrinsicsNames[kAccIntrinsicsDim] = {"xx", "yx", "yy", "zx", "zy", "zz"};
inline constexpr const char* kGyroIntrinsicsNames[kGyroIntrinsicsDim] = {"xx", "xy", "xz", "yx", "yy",
                                                                         "yz", "zx", "zy", "zz"};

/// [a]△ (B.55): [a]△ l_a = L_a a for the lower-triangular L_a of l_a.
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 3, 6> lowerTriangleOperator(const Eigen::MatrixBase<Derived>& a) {
  using T = typename Derived::Scalar;
  Eigen::Matrix<T, 3, 6> m = Eigen::Matrix<T, 3, 6>::Zero();
  m(0, 0) = a(0);
  m(1, 1) = a(0);
  m(1, 2) = a(1);
  m(2, 3) = a(0);
  m(2, 4) = a(1);
  m(2, 5) = a(2);
  return m;
}

/// [a]□ (B.56): [a]□ l_ω = L_ω a for the full L_ω of l_ω (row-major).
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 3, 9> rowMajorOperator(const Eigen::MatrixBase<Derived>& a) {
  using T = typename Derived::Scalar;
  Eigen::Matrix<T, 3, 9> m = Eigen::Matrix<T, 3, 9>::Zero();
  for (int r = 0; r < 3; ++r) m.template block<1, 3>(r, 3 * r) = a.transpose();
  return m;
}

/// l_a of a lower-triangular L_a (B.50); the upper entries are ignored.
inline Eigen::Matrix<double, 6, 1> accIntrinsicsVector(const Eigen::Matrix3d& L_a) {
  Eigen::Matrix<double, 6, 1> l;
  l << L_a(0, 0), L_a(1, 0), L_a(1, 1), L_a(2, 0), L_a(2, 1), L_a(2, 2);
  return l;
}

/// The lower-triangular L_a of l_a (B.50).
inline Eigen::Matrix3d accIntrinsicsMatrix(const Eigen::Matrix<double, 6, 1>& l) {
  Eigen::Matrix3d L;
  L << l(0), 0.0, 0.0, l(1), l(2), 0.0, l(3), l(4), l(5);
  return L;
}

/// l_ω of L_ω, row-major (B.51).
inline Eigen::Matrix<double, 9, 1> gyroIntrinsicsVector(const Eigen::Matrix3d& L_w) {
  Eigen::Matrix<double, 9, 1> l;
  for (int r = 0; r < 3; ++r) l.segment<3>(3 * r) = L_w.row(r).transpose();
  return l;
}

/// L_ω of l_ω (B.51).
inline Eigen::Matrix3d gyroIntrinsicsMatrix(const Eigen::Matrix<double, 9, 1>& l) {
  Eigen::Matrix3d L;
  for (int r = 0; r < 3; ++r) L.row(r) = l.segment<3>(3 * r).transpose();
  return L;
}

/// x = [l_a − l̄_a; l_ω − l̄_ω] (B.52-B.53): the correction that takes the nominal intrinsics
/// (L̄_a, L̄_ω) to (L_a, L_ω).
inline ImuIntrinsicsVector intrinsicsCorrection(const Eigen::Matrix3d& L_a, const Eigen::Matrix3d& L_w,
                                                const Eigen::Matrix3d& L_a_nominal,
                                                const Eigen::Matrix3d& L_w_nominal) {
  ImuIntrinsicsVector x;
  x << accIntrinsicsVector(L_a) - accIntrinsicsVector(L_a_nominal),
      gyroIntrinsicsVector(L_w) - gyroIntrinsicsVector(L_w_nominal);
  return x;
}

/// The inverse of intrinsicsCorrection: L_a = L̄_a + δL_a, L_ω = L̄_ω + δL_ω.
inline void applyIntrinsicsCorrection(const Eigen::Matrix3d& L_a_nominal, const Eigen::Matrix3d& L_w_nominal,
                                      const ImuIntrinsicsVector& x, Eigen::Matrix3d* L_a,
                                      Eigen::Matrix3d* L_w) {
  *L_a = L_a_nominal + accIntrinsicsMatrix(x.head<kAccIntrinsicsDim>());
  *L_w = L_w_nominal + gyroIntrinsicsMatrix(x.tail<kGyroIntrinsicsDim>());
}

/// The IMU intrinsics the estimator uses (issue 12's full-state output): the nominal ones, or the
/// online estimate (window.calibration.imu_intrinsics), with σ of [l_a; l_ω] (B.50-B.51) from the
/// last optimization's covariance, marginal over the window; 0 where an entry is not estimated.
struct ImuIntrinsicsEstimate {
  Eigen::Matrix3d L_a = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d L_w = Eigen::Matrix3d::Identity();
  ImuIntrinsicsVector sigma = ImuIntrinsicsVector::Zero();
};

}  // namespace msvio
