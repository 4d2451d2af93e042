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
  v.R_cb = cam.T_bc.R().transpose();
  v.p_bc = cam.T_bc.p;
  return v;
}

bool predictObservation(const PredictedView& view, const PredictionCamera& cam, const Eigen::Vector3d& p_w,
                        const InformationOptions& options, Eigen::Matrix<double, 2, 3>* F) {
  return predictObservation(view, cam, p_w, options, F, nullptr);
}

bool predictObservation(const PredictedView& view, const PredictionCamera& cam, const Eigen::Vector3d& p_w,
                        const InformationOptions& options, Eigen::Matrix<double, 2, 3>* F,
                        Eigen::Matrix<double, 2, 3>* Fr) {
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
  const Eigen::Matrix<double, 2, 3> B = tangentBasis(u);
  *F = -scale * B * view.R_cw;
  if (Fr) {
    // R_k ← R_k Exp(θ): x_c = R_bcᵀ (Exp(−θ) y − p_bc), y = R_kᵀ (l − p_k) = R_bc x_c + p_bc, so
    // ∂x_c/∂θ = R_bcᵀ [y]× and ∂r/∂θ = s B R_bcᵀ [y]×.
    const Eigen::Vector3d y = view.R_cb.transpose() * x_c + view.p_bc;
    Eigen::Matrix3d y_x;
    y_x << 0.0, -y.z(), y.y(), y.z(), 0.0, -y.x(), -y.y(), y.x(), 0.0;
    *Fr = scale * B * (view.R_cb * y_x);
  }
  return true;
}

bool predictObservation(const Pose& T_wb, const PredictionCamera& cam, const Eigen::Vector3d& p_w,
                        const InformationOptions& options, Eigen::Matrix<double, 2, 3>* F,
                        Eigen::Matrix<double, 2, 3>* Fr) {
  return predictObservation(predictedView(T_wb, cam), cam, p_w, options, F, Fr);
}

bool predictObservation(const Pose& T_wb, const PredictionCamera& cam, const Eigen::Vector3d& p_w,
                        const InformationOptions& options, Eigen::Matrix<double, 2, 3>* F) {
  return predictObservation(predictedView(T_wb, cam), cam, p_w, options, F);
}

Eigen::MatrixXd TrailInformation::lambda() const {
  if (U.cols() > 0 || !structured()) return U * U.transpose();
  if (block == 6) {
    // Pose states: with F̃_k = [F_k, Fr_k] (2×6) and K_k = F̃_kᵀ F_k, FᵀE has the blocks −K_k, so
    // Λ_jk = δ_jk F̃_jᵀF̃_j − K_j G⁻¹ K_kᵀ (6.21).
    const Eigen::Index dim = U.rows();
    Eigen::MatrixXd L = Eigen::MatrixXd::Zero(dim, dim);
    Eigen::Matrix3d G = Eigen::Matrix3d::Zero();
    for (const auto& Fk : F) G += Fk.transpose() * Fk;
    const Eigen::Matrix3d G_inv = G.inverse();
    std::vector<Eigen::Matrix<double, 2, 6>> Ft(F.size());
    for (size_t a = 0; a < F.size(); ++a) Ft[a] << F[a], Fr[a];
    for (size_t a = 0; a < F.size(); ++a) {
      const Eigen::Matrix<double, 6, 3> Ka = Ft[a].transpose() * F[a];
      for (size_t b = 0; b < F.size(); ++b) {
        const Eigen::Matrix<double, 6, 3> Kb = Ft[b].transpose() * F[b];
        Eigen::Matrix<double, 6, 6> blk = -Ka * G_inv * Kb.transpose();
        if (a == b) blk += Ft[a].transpose() * Ft[a];
        L.block<6, 6>(rows[a], rows[b]) = blk;
      }
    }
    return L;
  }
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

namespace {

/// The landmark's part of trailInformation once E = −[F_1; …; F_m] (2m × 3) is formed in E (a
/// dynamic or a fixed-capacity matrix: the same arithmetic either way, no heap allocation with the
/// latter): log det EᵀE and, when asked for, U. False when the rays do not fix the landmark.
template <typename EMatrix>
bool eliminateLandmark(EMatrix& E, int n, int s, const InformationOptions& options, TrailInformation* out) {
  const int m = static_cast<int>(out->F.size());
  for (int i = 0; i < m; ++i) E.template middleRows<2>(2 * i) = -out->F[static_cast<size_t>(i)];
  // Schur complement (6.21): Λ = Fᵀ(I − E(EᵀE)⁻¹Eᵀ)F = Fᵀ N Nᵀ F with E = Q [R; 0], N = Q's last
  // 2m − 3 columns (no inverse formed).
  const Eigen::HouseholderQR<Eigen::Ref<EMatrix>> qr(E);  // in place
  const Eigen::Vector3d r = qr.matrixQR().template topLeftCorner<3, 3>().diagonal().cwiseAbs();
  if (!(r.minCoeff() > 1e-9 * r.maxCoeff())) return false;  // parallel rays: the landmark is not fixed
  out->logdet_EtE = 2.0 * (std::log(r(0)) + std::log(r(1)) + std::log(r(2)));  // EᵀE = RᵀR
  out->first_row = out->rows.back();
  if (!options.low_rank_factor) return true;
  Eigen::MatrixXd Fc = Eigen::MatrixXd::Zero(2 * m, s * m);
  for (int i = 0; i < m; ++i) {
    Fc.block<2, 3>(2 * i, s * i) = out->F[static_cast<size_t>(i)];
    if (options.pose) Fc.block<2, 3>(2 * i, s * i + 3) = out->Fr[static_cast<size_t>(i)];
  }
  Fc.applyOnTheLeft(qr.householderQ().adjoint());
  const int k = 2 * m - 3;
  out->U = Eigen::MatrixXd::Zero(s * n, k);
  for (int i = 0; i < m; ++i) out->U.middleRows(out->rows[static_cast<size_t>(i)], s) = Fc.block(3, s * i, k, s).transpose();
  return true;
}

}  // namespace

TrailInformation trailInformation(const std::vector<PredictedView>& views, const PredictionCamera& cam,
                                  const Eigen::Vector3d& p_w, const InformationOptions& options,
                                  const std::vector<char>* observed) {
  const int n = static_cast<int>(views.size());
  const int s = options.pose ? 6 : 3;  // rows per keyframe: [p_k] or [p_k; θ_k]
  TrailInformation out;
  out.block = s;
  out.F.reserve(views.size());
  out.rows.reserve(views.size());
  if (options.pose) out.Fr.reserve(views.size());
  const int num_observed = observed ? static_cast<int>(observed->size()) : 0;
  for (int k = 0; k < n; ++k) {
    if (k < num_observed && !(*observed)[static_cast<size_t>(k)]) continue;  // a known keyframe that did not see it
    Eigen::Matrix<double, 2, 3> F, Fr;
    if (predictObservation(views[static_cast<size_t>(k)], cam, p_w, options, &F, options.pose ? &Fr : nullptr)) {
      out.rows.push_back(TrailInformation::rowOf(k, n, s));
      out.F.push_back(F);
      if (options.pose) out.Fr.push_back(Fr);
    }
  }
  const int m = static_cast<int>(out.F.size());
  out.visible_keyframes = m;
  out.U.resize(s * n, 0);
  auto none = [&out]() {  // Λ_l = 0: no factors either
    out.F.clear();
    out.Fr.clear();
    out.rows.clear();
    return out;
  };
  if (m < 2) return none();
  // (6.18)-(6.19): z = F p_{1:n} + E l over the m visible keyframes; F is block diagonal in the
  // visible positions (Fc, 2m × 3m), E = −[F_1; …; F_m] (2m × 3). Up to kMaxVisible keyframes E
  // lives on the stack.
  constexpr int kMaxVisible = 16;
  bool fixed;
  if (m <= kMaxVisible) {
    Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::ColMajor, 2 * kMaxVisible, 3> E(2 * m, 3);
    fixed = eliminateLandmark(E, n, s, options, &out);
  } else {
    Eigen::Matrix<double, Eigen::Dynamic, 3> E(2 * m, 3);
    fixed = eliminateLandmark(E, n, s, options, &out);
  }
  if (!fixed) return none();
  return out;
}

}  // namespace msvio::selection
