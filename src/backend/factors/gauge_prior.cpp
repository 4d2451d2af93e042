#include "msvio/backend/factors/gauge_prior.h"

#include "msvio/backend/manifold.h"
#include "msvio/core/so3.h"

namespace msvio {

GaugePriorFactor::GaugePriorFactor(const Pose& pose0, const GaugePriorOptions& options)
    : p0_(pose0.p),
      yaw0_(yawOf(pose0.R())),
      w_p_(1.0 / options.sigma_position),
      w_yaw_(1.0 / options.sigma_yaw) {}

bool GaugePriorFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  Eigen::Map<const Eigen::Vector3d> p(parameters[0]);
  const Eigen::Quaterniond q = Eigen::Map<const Eigen::Quaterniond>(parameters[0] + 3).normalized();
  const Eigen::Matrix3d R = q.toRotationMatrix();
  Eigen::Map<Eigen::Vector4d> r(residuals);
  r.head<3>() = w_p_ * (p - p0_);                            // (4.7), position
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
