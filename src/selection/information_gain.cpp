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

PredictedView predictedView(const Pose& T_wb, const PredictionCamera& cam) {
  const Eigen::Matrix3d R_wb = T_wb.R();
  PredictedView v;
  v.R_cw = (R_wb * cam.T_bc.R()).transpose();
  v.p_wc = T_wb.p + R_wb * cam.T_bc.p;
  return v;
}

bool predictObservation(const PredictedView& view, const PredictionCamera& cam, const Eigen::Vector3d& p_w,
                        const InformationOptions& options, Eigen::Matrix<double, 2, 3>* F) {
  // The landmark in the predicted camera frame, (R_k R_bc)ᵀ (l − (p_k + R_k p_bc)) of (6.15).
  const Eigen::Vector3d x_c = view.R_cw * (p_w - view.p_wc);
  if (!(x_c.z() > cam.min_depth_m)) return false;
  const double inv_z = 1.0 / x_c.z();
  const double u_px = cam.fx * x_c.x() * inv_z + cam.cx;
  const double v_px = cam.fy * x_c.y() * inv_z + cam.cy;
  if (!(u_px >= 0.0 && u_px < cam.width && v_px >= 0.0 && v_px < cam.height)) return false;
  const double d = x_c.norm();
  const Eigen::Vector3d u = x_c / d;  // the predicted unit bearing u_ckl (6.1.3)
  const double scale = options.weight_by_distance ? 1.0 / (cam.sigma_bearing_rad * d) : 1.0;
  // F_ckl of (6.17) (rank-2 form): ∂r/∂p_k = −B (R_k R_bc)ᵀ; ∂r/∂l = −F.
  *F = -scale * tangentBasis(u) * view.R_cw;
  return true;
}

bool predictObservation(const Pose& T_wb, const PredictionCamera& cam, const Eigen::Vector3d& p_w,
                        const InformationOptions& options, Eigen::Matrix<double, 2, 3>* F) {
  return predictObservation(predictedView(T_wb, cam), cam, p_w, options, F);
}

Eigen::MatrixXd TrailInformation::lambda() const {
  if (U.cols() > 0 || !structured()) return U * U.transpose();
  // (6.21) from the blocks: with J_k = F_kᵀF_k and G = Σ J_k = EᵀE, FᵀE has the blocks −J_k, so
  // Λ_jk = δ_jk J_j − J_j G⁻¹ J_k.
  const Eigen::Index dim = U.rows();
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(dim, dim);
  Eigen::Matrix3d G = Eigen::Matrix3d::Zero();
  for (const auto& Fk : F) G += Fk.transpose() * Fk;
  const Eigen::Matrix3d G_inv = G.inverse();
  for (size_t a = 0; a < F.size(); ++a) {
    const Eigen::Matrix3d Ja = F[a].transpose() * F[a];
    for (size_t b = 0; b < F.size(); ++b) {
      const Eigen::Matrix3d Jb = F[b].transpose() * F[b];
      L.block<3, 3>(rows[a], rows[b]) = (a == b ? Ja : Eigen::Matrix3d::Zero()) - Ja * G_inv * Jb;
    }
  }
  return L;
}

std::vector<PredictedView> predictedViews(const std::vector<Pose>& T_wb, const PredictionCamera& cam) {
  std::vector<PredictedView> out;
  out.reserve(T_wb.size());
  for (const Pose& T : T_wb) out.push_back(predictedView(T, cam));
  return out;
}

TrailInformation trailInformation(const std::vector<Pose>& T_wb, const PredictionCamera& cam,
                                  const Eigen::Vector3d& p_w, const InformationOptions& options) {
  return trailInformation(predictedViews(T_wb, cam), cam, p_w, options);
}

TrailInformation trailInformation(const std::vector<PredictedView>& views, const PredictionCamera& cam,
                                  const Eigen::Vector3d& p_w, const InformationOptions& options) {
  const int n = static_cast<int>(views.size());
  TrailInformation out;
  std::vector<int> seen;
  seen.reserve(views.size());
  out.F.reserve(views.size());
  for (int k = 0; k < n; ++k) {
    Eigen::Matrix<double, 2, 3> F;
    if (predictObservation(views[static_cast<size_t>(k)], cam, p_w, options, &F)) {
      seen.push_back(k);
      out.F.push_back(F);
    }
  }
  const int m = static_cast<int>(seen.size());
  out.visible_keyframes = m;
  out.U.resize(3 * n, 0);
  auto none = [&out]() {  // Λ_l = 0: no factors either
    out.F.clear();
    return out;
  };
  if (m < 2) return none();
  // (6.18)-(6.19): z = F p_{1:n} + E l over the m visible keyframes; F is block diagonal in the
  // visible positions (Fc, 2m × 3m), E = −[F_1; …; F_m] (2m × 3).
  Eigen::Matrix<double, Eigen::Dynamic, 3> E(2 * m, 3);
  for (int i = 0; i < m; ++i) E.middleRows<2>(2 * i) = -out.F[static_cast<size_t>(i)];
  // Schur complement (6.21): Λ = Fᵀ(I − E(EᵀE)⁻¹Eᵀ)F = Fᵀ N Nᵀ F with E = Q [R; 0], N = Q's last
  // 2m − 3 columns (no inverse formed).
  const Eigen::HouseholderQR<Eigen::Matrix<double, Eigen::Dynamic, 3>> qr(E);
  const Eigen::Vector3d r = qr.matrixQR().topLeftCorner<3, 3>().diagonal().cwiseAbs();
  if (!(r.minCoeff() > 1e-9 * r.maxCoeff())) return none();  // parallel rays: the landmark is not fixed
  out.logdet_EtE = 2.0 * (std::log(r(0)) + std::log(r(1)) + std::log(r(2)));  // EᵀE = RᵀR
  out.rows.reserve(seen.size());
  for (const int k : seen) out.rows.push_back(TrailInformation::rowOf(k, n));
  out.first_row = out.rows.back();
  if (!options.low_rank_factor) return out;
  Eigen::MatrixXd Fc = Eigen::MatrixXd::Zero(2 * m, 3 * m);
  for (int i = 0; i < m; ++i) Fc.block<2, 3>(2 * i, 3 * i) = out.F[static_cast<size_t>(i)];
  Fc.applyOnTheLeft(qr.householderQ().adjoint());
  const int k = 2 * m - 3;
  out.U = Eigen::MatrixXd::Zero(3 * n, k);
  for (int i = 0; i < m; ++i) out.U.middleRows<3>(out.rows[static_cast<size_t>(i)]) = Fc.block(3, 3 * i, k, 3).transpose();
  return out;
}

}  // namespace msvio::selection
