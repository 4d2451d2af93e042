#include "msvio/backend/factors/gauge_prior.h"

#include <cmath>

#include "msvio/backend/manifold.h"
#include "msvio/core/so3.h"

namespace msvio {

GaugePriorFactor::GaugePriorFactor(const Pose& pose0, const GaugePriorOptions& options)
    : p0_(pose0.p),
      R0_(pose0.R()),
      yaw_kind_(options.yaw != GaugeYaw::kAuto ? options.yaw
                : pose0.R()(2, 2) >= std::cos(M_PI / 4.0) ? GaugeYaw::kZyx
                                                           : GaugeYaw::kHeading),
      yaw0_(yawOf(pose0.R())),
      w_p_(1.0 / options.sigma_position),
      w_yaw_(1.0 / options.sigma_yaw) {}

bool GaugePriorFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  Eigen::Map<const Eigen::Vector3d> p(parameters[0]);
  const Eigen::Quaterniond q = Eigen::Map<const Eigen::Quaterniond>(parameters[0] + 3).normalized();
  const Eigen::Matrix3d R = q.toRotationMatrix();
  Eigen::Map<Eigen::Vector4d> r(residuals);
  r.head<3>() = w_p_ * (p - p0_);                            // (4.7), position
  if (yaw_kind_ == GaugeYaw::kHeading) {
    // The heading of R relative to R_0 about the world vertical (see the header).
    const Eigen::Matrix3d N = R * R0_.transpose();
    const double n1 = N(1, 0) - N(0, 1), n2 = N(0, 0) + N(1, 1);  // headingOf's arguments
    const double m2 = n1 * n1 + n2 * n2;
    r[3] = w_yaw_ * headingOf(N);
    if (jacobians == nullptr || jacobians[0] == nullptr) return true;
    Eigen::Map<Eigen::Matrix<double, 4, 7, Eigen::RowMajor>> J(jacobians[0]);
    J.setZero();
    J.topLeftCorner<3, 3>() = w_p_ * Eigen::Matrix3d::Identity();
    if (!(m2 > 1e-18)) return false;  // turned upside down relative to R_0: heading undefined
    Eigen::RowVector3d J_yaw;
    for (int j = 0; j < 3; ++j) {
      const Eigen::Matrix3d dN = R * skew(Eigen::Vector3d::Unit(j)) * R0_.transpose();
      const double dn1 = dN(1, 0) - dN(0, 1), dn2 = dN(0, 0) + dN(1, 1);
      J_yaw(j) = w_yaw_ * (n2 * dn1 - n1 * dn2) / m2;
    }
    ambientFromTangent<1>(J_yaw, q, J.bottomRightCorner<1, 4>());
    return true;
  }
  r[3] = w_yaw_ * wrapAngle(yawOf(R) - yaw0_);               // (4.7), shortest angular distance
  if (jacobians == nullptr || jacobians[0] == nullptr) return true;
  Eigen::Map<Eigen::Matrix<double, 4, 7, Eigen::RowMajor>> J(jacobians[0]);
  J.setZero();
  J.topLeftCorner<3, 3>() = w_p_ * Eigen::Matrix3d::Identity();  // (4.10); (4.11), (4.12) are zero
  const double a = R(0, 0), b = R(1, 0);
  const double n2 = a * a + b * b;
  if (!(n2 > 1e-18)) return false;  // yaw undefined at ±90° pitch
  const Eigen::RowVector3d da(0.0, -R(0, 2), R(0, 1));
  const Eigen::RowVector3d db(0.0, -R(1, 2), R(1, 1));
  const Eigen::RowVector3d J_yaw = w_yaw_ * (a * db - b * da) / n2;  // (4.19)-(4.22)
  ambientFromTangent<1>(J_yaw, q, J.bottomRightCorner<1, 4>());
  return true;
}

}  // namespace msvio
