#include "msvio/odom/body_output.h"

#include "msvio/core/so3.h"

namespace msvio {

ImuToBody::ImuToBody(const Pose& T_bi, const Eigen::Matrix3d& L_w, bool identity)
    : T_ib_(T_bi.inverse()), L_w_(L_w), identity_(identity) {}

NavState ImuToBody::apply(const NavState& x, const Eigen::Vector3d& omega_i) const {
  if (identity_) return x;
  NavState b = x;
  const Eigen::Matrix3d R_wi = x.q.toRotationMatrix();
  b.q = (x.q * T_ib_.q).normalized();
  b.p = x.p + R_wi * T_ib_.p;
  b.v = x.v + R_wi * omega_i.cross(T_ib_.p);
  return b;
}

Eigen::Matrix<double, 15, 15> ImuToBody::jacobian(const NavState& x, const Eigen::Vector3d& omega_i) const {
  Eigen::Matrix<double, 15, 15> J = Eigen::Matrix<double, 15, 15>::Identity();
  if (identity_) return J;
  const Eigen::Matrix3d R_wi = x.q.toRotationMatrix();
  const Eigen::Vector3d& p_ib = T_ib_.p;
  J.block<3, 3>(0, 3) = -R_wi * skew(p_ib);
  J.block<3, 3>(3, 3) = T_ib_.R().transpose();
  J.block<3, 3>(6, 3) = -R_wi * skew(Eigen::Vector3d(omega_i.cross(p_ib)));
  J.block<3, 3>(6, 12) = R_wi * skew(p_ib) * L_w_;
  return J;
}

Eigen::MatrixXd ImuToBody::covariance(const Eigen::MatrixXd& cov, const NavState& x,
                                      const Eigen::Vector3d& omega_i) const {
  const Eigen::Index n = cov.rows();
  if (identity_ || cov.cols() != n || (n != 6 && n != 9 && n != 15)) return cov;
  const Eigen::MatrixXd J = jacobian(x, omega_i).topLeftCorner(n, n);
  return J * cov * J.transpose();
}

}  // namespace msvio
