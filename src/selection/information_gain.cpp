#include "msvio/selection/information_gain.h"

#include <Eigen/Householder>
#include <Eigen/QR>
#include <cmath>

namespace msvio::selection {

Eigen::Matrix<double, 2, 3> tangentBasis(const Eigen::Vector3d& u) {
  const Eigen::Vector3d a = std::abs(u.z()) < 0.9 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d b1 = a.cross(u).normalized();
  const Eigen::Vector3d b2 = u.cross(b1);
  Eigen::Matrix<double, 2, 3> B;
  B.row(0) = b1.transpose();
  B.row(1) = b2.transpose();
  return B;
}

Eigen::Vector2d bearingResidual(const Eigen::Matrix3d& R_wb, const Eigen::Vector3d& p_wb,
                                const PredictionCamera& cam, const Eigen::Vector3d& u, double scale,
                                const Eigen::Vector3d& p_w) {
  // (6.15) with [u]× replaced by its rank-2 part B (same information): B (R_k R_bc)ᵀ (l − (p_k + R_k p_bc)).
  const Eigen::Matrix3d R_wc = R_wb * cam.T_bc.R();
  return scale * tangentBasis(u) * (R_wc.transpose() * (p_w - (p_wb + R_wb * cam.T_bc.p)));
}

bool predictObservation(const Pose& T_wb, const PredictionCamera& cam, const Eigen::Vector3d& p_w,
                        const InformationOptions& options, Eigen::Matrix<double, 2, 3>* F) {
  const Eigen::Matrix3d R_wb = T_wb.R();
  const Eigen::Matrix3d R_wc = R_wb * cam.T_bc.R();
  // The landmark in the predicted camera frame, (R_k R_bc)ᵀ (l − (p_k + R_k p_bc)) of (6.15).
  const Eigen::Vector3d x_c = R_wc.transpose() * (p_w - (T_wb.p + R_wb * cam.T_bc.p));
  if (!(x_c.z() > cam.min_depth_m)) return false;
  const double u_px = cam.fx * x_c.x() / x_c.z() + cam.cx;
  const double v_px = cam.fy * x_c.y() / x_c.z() + cam.cy;
  if (!(u_px >= 0.0 && u_px < cam.width && v_px >= 0.0 && v_px < cam.height)) return false;
  const double d = x_c.norm();
  const Eigen::Vector3d u = x_c / d;  // the predicted unit bearing u_ckl (6.1.3)
  const double scale = options.weight_by_distance ? 1.0 / (cam.sigma_bearing_rad * d) : 1.0;
  // F_ckl of (6.17) (rank-2 form): ∂r/∂p_k = −B (R_k R_bc)ᵀ; ∂r/∂l = −F.
  *F = -scale * tangentBasis(u) * R_wc.transpose();
  return true;
}

TrailInformation trailInformation(const std::vector<Pose>& T_wb, const PredictionCamera& cam,
                                  const Eigen::Vector3d& p_w, const InformationOptions& options) {
  const int n = static_cast<int>(T_wb.size());
  TrailInformation out;
  std::vector<int> seen;
  std::vector<Eigen::Matrix<double, 2, 3>> F_k;
  seen.reserve(T_wb.size());
  F_k.reserve(T_wb.size());
  for (int k = 0; k < n; ++k) {
    Eigen::Matrix<double, 2, 3> F;
    if (predictObservation(T_wb[static_cast<size_t>(k)], cam, p_w, options, &F)) {
      seen.push_back(k);
      F_k.push_back(F);
    }
  }
  const int m = static_cast<int>(seen.size());
  out.visible_keyframes = m;
  if (m < 2) {
    out.U.resize(3 * n, 0);
    return out;
  }
  // (6.18)-(6.19): z = F p_{1:n} + E l over the m visible keyframes; F is block diagonal in the
  // visible positions (Fc, 2m × 3m), E = −[F_1; …; F_m] (2m × 3).
  Eigen::Matrix<double, Eigen::Dynamic, 3> E(2 * m, 3);
  Eigen::MatrixXd Fc = Eigen::MatrixXd::Zero(2 * m, 3 * m);
  for (int i = 0; i < m; ++i) {
    E.middleRows<2>(2 * i) = -F_k[static_cast<size_t>(i)];
    Fc.block<2, 3>(2 * i, 3 * i) = F_k[static_cast<size_t>(i)];
  }
  // Schur complement (6.21): Λ = Fᵀ(I − E(EᵀE)⁻¹Eᵀ)F = Fᵀ N Nᵀ F with E = Q [R; 0], N = Q's last
  // 2m − 3 columns (no inverse formed).
  const Eigen::HouseholderQR<Eigen::Matrix<double, Eigen::Dynamic, 3>> qr(E);
  const Eigen::Vector3d r = qr.matrixQR().topLeftCorner<3, 3>().diagonal().cwiseAbs();
  if (!(r.minCoeff() > 1e-9 * r.maxCoeff())) {  // parallel rays: the landmark is not fixed
    out.U.resize(3 * n, 0);
    return out;
  }
  Fc.applyOnTheLeft(qr.householderQ().adjoint());
  const int k = 2 * m - 3;
  out.U = Eigen::MatrixXd::Zero(3 * n, k);
  for (int i = 0; i < m; ++i) {
    out.U.middleRows<3>(TrailInformation::rowOf(seen[static_cast<size_t>(i)], n)) =
        Fc.block(3, 3 * i, k, 3).transpose();
  }
  out.first_row = TrailInformation::rowOf(seen.back(), n);
  return out;
}

}  // namespace msvio::selection
