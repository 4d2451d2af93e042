#include "msvio/backend/factors/interpolated_reprojection_factor.h"

#include <cmath>

#include "msvio/backend/factors/reprojection_factor.h"
#include "msvio/backend/manifold.h"
#include "msvio/core/so3.h"

namespace msvio {
namespace {

/// The interpolated pose (F.7-F.8) and its tangent Jacobians with respect to the two blocks.
struct InterpolatedPose {
  Eigen::Vector3d p;
  Eigen::Matrix3d R;
  double wp_a = 1.0, wp_b = 0.0;  // ∂p(t)/∂p_a, ∂p(t)/∂p_b (times I)
  Eigen::Matrix3d Jth_a = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d Jth_b = Eigen::Matrix3d::Zero();
};

Eigen::Quaterniond blockQuaternion(const double* pose) {
  return Eigen::Map<const Eigen::Quaterniond>(pose + 3).normalized();
}

InterpolatedPose interpolate(double const* const* parameters, const PoseInterpolation& s, bool jacobians) {
  InterpolatedPose out;
  const double* pa = parameters[s.a];
  const Eigen::Quaterniond q_a = blockQuaternion(pa);
  if (!s.interpolated()) {
    out.p = Eigen::Map<const Eigen::Vector3d>(pa);
    out.R = q_a.toRotationMatrix();
    return out;
  }
  const double* pb = parameters[s.b];
  const double l = s.lambda;
  const Eigen::Vector3d phi = logQuat(q_a.conjugate() * blockQuaternion(pb));  // φ = Log(R_aᵀ R_b)
  const Eigen::Vector3d lphi = l * phi;
  out.p = (1.0 - l) * Eigen::Map<const Eigen::Vector3d>(pa) + l * Eigen::Map<const Eigen::Vector3d>(pb);  // (F.7)
  out.R = q_a.toRotationMatrix() * expSO3(lphi);                                                        // (F.8)
  out.wp_a = 1.0 - l;
  out.wp_b = l;
  if (jacobians) {
    const Eigen::Matrix3d Jr_l = rightJacobian(lphi);
    out.Jth_b = l * Jr_l * rightJacobianInverse(phi);
    out.Jth_a = expSO3(lphi).transpose() - l * Jr_l * rightJacobianInverse(Eigen::Vector3d(-phi));
  }
  return out;
}

}  // namespace

Pose interpolatePose(const double* pose_a, const double* pose_b, double lambda) {
  const double* params[2] = {pose_a, pose_b};
  const InterpolatedPose T = interpolate(params, {0, 1, lambda}, false);
  return Pose(Eigen::Quaterniond(T.R).normalized(), T.p);
}

InterpolatedReprojectionFactor::InterpolatedReprojectionFactor(int num_poses, const PoseInterpolation& anchor,
                                                               const PoseInterpolation& observer, int landmark_dim,
                                                               const Eigen::Vector2d& h_i, const Eigen::Vector2d& z_j,
                                                               const Pose& T_b_ci, const Pose& T_b_cj,
                                                               const Eigen::Matrix2d& sqrt_info)
    : num_poses_(num_poses),
      anchor_(anchor),
      observer_(observer),
      landmark_dim_(landmark_dim),
      h_i_(h_i.x(), h_i.y(), 1.0),
      z_j_(z_j),
      R_b_ci_(T_b_ci.R()),
      R_b_cj_(T_b_cj.R()),
      p_b_ci_(T_b_ci.p),
      p_b_cj_(T_b_cj.p),
      sqrt_info_(sqrt_info) {
  set_num_residuals(2);
  for (int k = 0; k < num_poses; ++k) mutable_parameter_block_sizes()->push_back(7);
  mutable_parameter_block_sizes()->push_back(landmark_dim);
}

bool InterpolatedReprojectionFactor::Evaluate(double const* const* parameters, double* residuals,
                                              double** jacobians) const {
  const bool want = jacobians != nullptr;
  const InterpolatedPose Ti = interpolate(parameters, anchor_, want);
  const InterpolatedPose Tj = interpolate(parameters, observer_, want);
  const double* lm = parameters[num_poses_];
  const double rho = landmark_dim_ == 3 ? lm[2] : lm[0];
  if (!(std::abs(rho) > 1e-12)) return false;
  const Eigen::Vector3d h = landmark_dim_ == 3 ? Eigen::Vector3d(lm[0], lm[1], 1.0) : h_i_;
  // (3.136)-(3.142) at the interpolated poses.
  const Eigen::Vector3d p_bi = R_b_ci_ * (h / rho) + p_b_ci_;
  const Eigen::Vector3d p_w = Ti.R * p_bi + Ti.p;
  const Eigen::Vector3d p_bj = Tj.R.transpose() * (p_w - Tj.p);
  const Eigen::Vector3d a = R_b_cj_.transpose() * (p_bj - p_b_cj_);
  if (!(std::abs(a.z()) > kMinProjectionDepth)) return false;
  Eigen::Map<Eigen::Vector2d> r(residuals);
  r = sqrt_info_ * (a.head<2>() / a.z() - z_j_);
  if (!want) return true;

  // Tangent Jacobians with respect to the interpolated poses (3.145, 3.146, 3.155, 3.164) ...
  const Eigen::Matrix<double, 2, 3> S_dz = sqrt_info_ * projectionJacobian(a);
  const Eigen::Matrix<double, 2, 3> M = S_dz * R_b_cj_.transpose() * Tj.R.transpose();  // ∂r/∂p_w
  const Eigen::Matrix<double, 2, 3> Jp_i = M;
  const Eigen::Matrix<double, 2, 3> Jth_i = -M * Ti.R * skew(p_bi);
  const Eigen::Matrix<double, 2, 3> Jp_j = -M;
  const Eigen::Matrix<double, 2, 3> Jth_j = S_dz * R_b_cj_.transpose() * skew(p_bj);
  // ... then through the interpolation to the keyframe blocks (F.17-F.24).
  Eigen::Matrix<double, 2, 6> Jt[kMaxPoses];
  for (int k = 0; k < num_poses_; ++k) Jt[k].setZero();
  auto chain = [&](const PoseInterpolation& s, const InterpolatedPose& T, const Eigen::Matrix<double, 2, 3>& Jp,
                   const Eigen::Matrix<double, 2, 3>& Jth) {
    Jt[s.a].leftCols<3>() += T.wp_a * Jp;
    Jt[s.a].rightCols<3>() += Jth * T.Jth_a;
    if (!s.interpolated()) return;
    Jt[s.b].leftCols<3>() += T.wp_b * Jp;
    Jt[s.b].rightCols<3>() += Jth * T.Jth_b;
  };
  chain(anchor_, Ti, Jp_i, Jth_i);
  chain(observer_, Tj, Jp_j, Jth_j);
  for (int k = 0; k < num_poses_; ++k) {
    if (jacobians[k] == nullptr) continue;
    Eigen::Map<Eigen::Matrix<double, 2, 7, Eigen::RowMajor>> J(jacobians[k]);
    J.leftCols<3>() = Jt[k].leftCols<3>();
    ambientFromTangent<2>(Jt[k].rightCols<3>(), blockQuaternion(parameters[k]), J.rightCols<4>());
  }
  if (jacobians[num_poses_] != nullptr) {
    const Eigen::Matrix<double, 2, 3> J_pci = M * Ti.R * R_b_ci_;  // (F.25)
    const double ir = 1.0 / rho;
    if (landmark_dim_ == 3) {
      Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> J(jacobians[num_poses_]);
      Eigen::Matrix3d dp_dl;
      dp_dl << ir, 0.0, -lm[0] * ir * ir, 0.0, ir, -lm[1] * ir * ir, 0.0, 0.0, -ir * ir;
      J = J_pci * dp_dl;
    } else {
      Eigen::Map<Eigen::Vector2d> J(jacobians[num_poses_]);
      J = J_pci * h_i_ * (-ir * ir);  // ∂p_ci/∂ρ = −h_i / ρ²
    }
  }
  return true;
}

}  // namespace msvio
