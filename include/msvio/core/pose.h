#pragma once
/// @file Rigid-body pose T_ab = (q_ab, p_ab): maps b-frame coordinates into frame a,
/// x_a = R_ab x_b + p_ab (A.5).

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "msvio/core/so3.h"
#include "msvio/core/time.h"

namespace msvio {

struct Pose {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();  ///< rotation R_ab (unit, Hamilton)
  Eigen::Vector3d p = Eigen::Vector3d::Zero();            ///< translation p_ab [m]

  Pose() = default;
  Pose(const Eigen::Quaterniond& q_in, const Eigen::Vector3d& p_in) : q(q_in), p(p_in) {}

  Eigen::Matrix3d R() const { return q.toRotationMatrix(); }
  Pose inverse() const {
    const Eigen::Quaterniond qi = q.conjugate();
    return Pose(qi, -(qi * p));
  }
  Pose operator*(const Pose& o) const { return Pose((q * o.q).normalized(), p + q * o.p); }
  Eigen::Vector3d operator*(const Eigen::Vector3d& x) const { return q * x + p; }
  Eigen::Matrix4d matrix() const {
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T.topLeftCorner<3, 3>() = R();
    T.topRightCorner<3, 1>() = p;
    return T;
  }
  static Pose fromMatrix(const Eigen::Matrix4d& T) {
    return Pose(Eigen::Quaterniond(Eigen::Matrix3d(T.topLeftCorner<3, 3>())).normalized(),
                T.topRightCorner<3, 1>());
  }
};

/// The 4-DOF frame change T — a turn about the world vertical and a translation — that puts
/// `from` onto `to`: Rz(ψ) with ψ = headingOf(R_to R_fromᵀ), the turn that best takes from's
/// attitude onto to's, and t = p_to − Rz(ψ) p_from (thesis H.4-H.6, 4.4.2). For a level body ψ is
/// the ZYX yaw difference to first order; for a body far from level (EuRoC's x-up IMU) the ZYX
/// yaw difference mixes the two attitudes' tilt difference into the turn.
inline Pose fourDofChange(const Pose& to, const Pose& from) {
  const Eigen::Matrix3d R = rotZ(headingOf(Eigen::Matrix3d((to.q * from.q.conjugate()).toRotationMatrix())));
  return Pose(Eigen::Quaterniond(R), to.p - R * from.p);
}

/// A pose with a time stamp, e.g. one row of a TUM trajectory.
struct StampedPose {
  Timestamp t_ns = 0;
  Pose pose;
};

using Trajectory = std::vector<StampedPose>;

}  // namespace msvio
