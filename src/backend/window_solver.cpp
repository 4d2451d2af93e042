// WindowSolver: evaluation, linearization, the reduced (Schur) solves and the covariance. Problem
// assembly (blocks, residuals, priors): window_solver_problem.cpp; the trust-region loop and its
// steps: window_solver_trust_region.cpp.
#include "msvio/backend/window_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <utility>

#include "msvio/core/so3.h"
#include "window_solver_internal.h"

namespace msvio {

namespace {

// ceres::Corrector (Triggs et al., "Bundle adjustment — a modern synthesis", 2000): with s = |r|²
// and ρ = [ρ(s), ρ′(s), ρ″(s)], J ← √ρ′ (I − α/s r rᵀ) J and r ← √ρ′/(1 − α) r, where
// α = 1 − √(1 + 2sρ″/ρ′) when ρ″ > 0, else α = 0 (then r and J are only scaled by √ρ′; this is the
// case of the Cauchy loss everywhere). Returns ½ρ(s). `jac[b]` is rows × cols[b], column-major.
double applyLoss(const ceres::LossFunction* loss, double* r, int rows, double* const* jac, const int* cols,
                 int num_blocks) {
  double s = 0.0;
  for (int i = 0; i < rows; ++i) s += r[i] * r[i];
  if (loss == nullptr) return 0.5 * s;
  double rho[3];
  loss->Evaluate(s, rho);
  const double sqrt_rho1 = std::sqrt(std::max(rho[1], 0.0));
  double residual_scaling = sqrt_rho1, alpha_sq_norm = 0.0;
  if (s > 0.0 && rho[2] > 0.0 && rho[1] > 0.0) {
    const double D = 1.0 + 2.0 * s * rho[2] / rho[1];
    const double alpha = 1.0 - std::sqrt(D);
    residual_scaling = sqrt_rho1 / (1.0 - alpha);
    alpha_sq_norm = alpha / s;
  }
  if (jac != nullptr) {
    for (int b = 0; b < num_blocks; ++b) {
      for (int c = 0; c < cols[b]; ++c) {
        double* col = jac[b] + static_cast<ptrdiff_t>(c) * rows;
        double dot = 0.0;
        if (alpha_sq_norm != 0.0) {
          for (int i = 0; i < rows; ++i) dot += r[i] * col[i];
        }
        for (int i = 0; i < rows; ++i) col[i] = sqrt_rho1 * (col[i] - alpha_sq_norm * r[i] * dot);
      }
    }
  }
  for (int i = 0; i < rows; ++i) r[i] *= residual_scaling;
  return 0.5 * rho[0];
}

using RowMajorMap = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;
using ColMap = Eigen::Map<Eigen::MatrixXd>;
using ConstColMap = Eigen::Map<const Eigen::MatrixXd>;


}  // namespace

bool WindowSolver::evaluate(const double* x, const double* l, const double* g, bool jacobians, Evaluation& e) {
  double cost = 0.0;
  if (jacobians) {
    for (int k = 0; k < num_kf_; ++k) {
      const double* q = x + kStride * k + 3;
      plus_jac_[k] = quaternionPlusJacobian(Eigen::Quaterniond(q[3], q[0], q[1], q[2]));
    }
    for (size_t k = 0; k < globals_.size(); ++k) {
      if (globals_[k].manifold != BlockManifold::kPose) continue;
      const double* q = g + globals_[k].x_offset + 3;
      global_plus_jac_[k] = quaternionPlusJacobian(Eigen::Quaterniond(q[3], q[0], q[1], q[2]));
    }
  }
  // Landmark residuals (pose_a, pose_o, λ, globals...) or (λ, globals...).
  constexpr int kMaxBlocks = 3 + kMaxGlobalsPerLandmarkResidual;
  for (size_t i = 0; i < lm_res_.size(); ++i) {
    const LandmarkResidual& res = lm_res_[i];
    LandmarkEval& ev = e.lm[i];
    const double* lm = l + static_cast<ptrdiff_t>(dim_) * res.landmark;
    Eigen::Matrix<double, 2, 7, Eigen::RowMajor> Ja, Jo;
    double Jg_amb[kMaxGlobalsPerLandmarkResidual][2 * 7];  // 2 × ambient, row-major (Ceres' layout)
    double jl[6];  // 2 × dim_, row-major (Ceres' layout)
    const bool on_poses = res.anchor >= 0;
    const double* params[kMaxBlocks];
    double* jac[kMaxBlocks];
    int nb = 0;
    if (on_poses) {
      params[nb] = x + kStride * res.anchor;
      jac[nb++] = Ja.data();
      params[nb] = x + kStride * res.observer;
      jac[nb++] = Jo.data();
    }
    params[nb] = lm;
    jac[nb++] = jl;
    for (int k = 0; k < res.num_globals; ++k) {
      params[nb] = g + globals_[static_cast<size_t>(res.globals[k])].x_offset;
      jac[nb++] = Jg_amb[k];
    }
    if (!res.cost->Evaluate(params, ev.r.data(), jacobians ? jac : nullptr)) return false;
    if (!jacobians) {
      cost += applyLoss(res.loss, ev.r.data(), 2, nullptr, nullptr, 0);
      continue;
    }
    for (int c = 0; c < dim_; ++c) {
      ev.Jl(0, c) = jl[c];
      ev.Jl(1, c) = jl[dim_ + c];
    }
    double* tj[kMaxBlocks];
    int cols[kMaxBlocks];
    int nt = 0;
    if (on_poses) {
      ev.Ja.leftCols<3>() = Ja.leftCols<3>();
      ev.Ja.rightCols<3>().noalias() = Ja.rightCols<4>() * plus_jac_[res.anchor];
      ev.Jo.leftCols<3>() = Jo.leftCols<3>();
      ev.Jo.rightCols<3>().noalias() = Jo.rightCols<4>() * plus_jac_[res.observer];
      tj[nt] = ev.Ja.data();
      cols[nt++] = 6;
      tj[nt] = ev.Jo.data();
      cols[nt++] = 6;
    }
    tj[nt] = ev.Jl.data();
    cols[nt++] = dim_;
    for (int k = 0; k < res.num_globals; ++k) {
      const GlobalBlock& gb = globals_[static_cast<size_t>(res.globals[k])];
      auto& T = e.lm_global[static_cast<size_t>(res.global_jacobians + k)];
      const RowMajorMap A(Jg_amb[k], 2, gb.ambient);
      if (gb.manifold == BlockManifold::kPose) {
        T.leftCols<3>() = A.leftCols<3>();
        T.block<2, 3>(0, 3).noalias() = A.rightCols<4>() * global_plus_jac_[static_cast<size_t>(res.globals[k])];
      } else {
        T.leftCols(gb.tangent) = A;
      }
      tj[nt] = T.data();
      cols[nt++] = gb.tangent;
    }
    cost += applyLoss(res.loss, ev.r.data(), 2, tj, cols, nt);
  }
  // Residuals on state blocks.
  for (const StateResidual& res : state_res_) {
    const double* params[kMaxStateBlocks];
    double* amb[kMaxStateBlocks];
    double* tan[kMaxStateBlocks];
    int cols[kMaxStateBlocks];
    double* r = e.state.data() + res.offset;
    double* J = r + res.rows;
    size_t amb_off = 0;
    int col = 0;
    for (int b = 0; b < res.num_blocks; ++b) {
      const SolverBlock& kb = res.blocks[b];
      params[b] = value(x, g, kb);
      amb[b] = amb_scratch_.data() + amb_off;
      amb_off += static_cast<size_t>(res.rows) * static_cast<size_t>(ambientSize(kb));
      cols[b] = tangentSize(kb);
      tan[b] = J + static_cast<ptrdiff_t>(col) * res.rows;
      col += cols[b];
    }
    if (!res.cost->Evaluate(params, r, jacobians ? amb : nullptr)) return false;
    if (jacobians) {
      for (int b = 0; b < res.num_blocks; ++b) {
        const SolverBlock& kb = res.blocks[b];
        const RowMajorMap A(amb[b], res.rows, ambientSize(kb));
        ColMap T(tan[b], res.rows, cols[b]);
        if (onPoseManifold(kb)) {
          T.leftCols(3) = A.leftCols(3);
          T.rightCols(3).noalias() = A.rightCols(4) * quaternionJacobian(kb);
        } else {
          T = A;
        }
      }
      cost += applyLoss(res.loss, r, res.rows, tan, cols, res.num_blocks);
    } else {
      cost += applyLoss(res.loss, r, res.rows, nullptr, nullptr, 0);
    }
  }
  // Marginalization priors r = r0 + J_p (x ⊟ x̂) (3.202, exact Log as in MarginalizationFactor).
  for (const PriorTerm& t : priors_) {
    const MarginalizationPrior& p = *t.prior;
    double* dx = e.prior_dx.data() + t.dx_offset;
    size_t rot = t.rot_offset;
    for (size_t b = 0; b < t.blocks.size(); ++b) {
      const SolverBlock& kb = t.blocks[b];
      const double* xb = value(x, g, kb);
      const double* x0 = p.x0[b].data();
      double* o = dx + t.col[b];
      if (onPoseManifold(kb)) {
        for (int i = 0; i < 3; ++i) o[i] = xb[i] - x0[i];
        const Eigen::Quaterniond err = Eigen::Map<const Eigen::Quaterniond>(x0 + 3).normalized().conjugate() *
                                       Eigen::Map<const Eigen::Quaterniond>(xb + 3).normalized();
        const Eigen::Vector3d th = logQuat(err);
        Eigen::Map<Eigen::Vector3d>(o + 3) = th;
        if (jacobians) e.prior_D[rot] = rightJacobianInverse(th);
        ++rot;
      } else {
        const int n = tangentSize(kb);
        for (int i = 0; i < n; ++i) o[i] = xb[i] - x0[i];
      }
    }
    Eigen::Map<Eigen::VectorXd> r(e.prior_r.data() + t.r_offset, p.r0.size());
    r = p.r0;
    r.noalias() += p.J * Eigen::Map<const Eigen::VectorXd>(dx, p.tangentDim());
    cost += 0.5 * r.squaredNorm();
  }
  if (!std::isfinite(cost)) return false;
  e.cost = cost;
  return true;
}

template <int D>
void WindowSolver::linearizeLandmarks() {
  using JlD = Eigen::Matrix<double, 2, D>;
  const int M = numLandmarks();
  for (int i = 0; i < M; ++i) {
    Eigen::Matrix<double, D, D> H = Eigen::Matrix<double, D, D>::Zero();
    Eigen::Matrix<double, D, 1> g = Eigen::Matrix<double, D, 1>::Zero();
    for (int t = touch_begin_[i]; t < touch_begin_[i + 1]; ++t) u_[t].setZero();
    for (int j = res_begin_[i]; j < res_begin_[i + 1]; ++j) {
      const int ri = res_index_[j];
      const LandmarkResidual& res = lm_res_[ri];
      const LandmarkEval& ev = cur_.lm[ri];
      const JlD Jl = ev.Jl.template leftCols<D>();
      H.noalias() += Jl.transpose() * Jl;
      g.noalias() += Jl.transpose() * ev.r;
      if (res.num_globals > 0) linearizeGlobalTerms<D>(ri);
      if (res.anchor < 0) continue;
      // Only the lower triangle of Hpp_ is kept (diagonal blocks in full).
      const int a = global_dim_ + 15 * res.anchor, o = global_dim_ + 15 * res.observer;
      Hpp_.block<6, 6>(a, a).noalias() += ev.Ja.transpose() * ev.Ja;
      Hpp_.block<6, 6>(o, o).noalias() += ev.Jo.transpose() * ev.Jo;
      if (a > o) {
        Hpp_.block<6, 6>(a, o).noalias() += ev.Ja.transpose() * ev.Jo;
      } else if (o > a) {
        Hpp_.block<6, 6>(o, a).noalias() += ev.Jo.transpose() * ev.Ja;
      } else {
        const Eigen::Matrix<double, 6, 6> C = ev.Ja.transpose() * ev.Jo;
        Hpp_.block<6, 6>(a, a) += C + C.transpose();
      }
      gp_.segment<6>(a).noalias() += ev.Ja.transpose() * ev.r;
      gp_.segment<6>(o).noalias() += ev.Jo.transpose() * ev.r;
      u_[res_touch_[kTouchSlots * static_cast<size_t>(ri)]].template leftCols<D>().noalias() +=
          ev.Ja.transpose() * Jl;
      u_[res_touch_[kTouchSlots * static_cast<size_t>(ri) + 1]].template leftCols<D>().noalias() +=
          ev.Jo.transpose() * Jl;
    }
    Hll_[i].topLeftCorner<D, D>() = H;
    gl_.segment<D>(D * i) = g;
  }
}

template <int D>
void WindowSolver::linearizeGlobalTerms(int ri) {
  // The residual's blocks: its poses (if any), then its globals; every pair with at least one
  // global enters the lower triangle of Hpp_ (globals come first in the reduced state, so a
  // pose–global block sits at (pose row, global column)), each global its gradient and its
  // landmark coupling u.
  const LandmarkResidual& res = lm_res_[static_cast<size_t>(ri)];
  const LandmarkEval& ev = cur_.lm[static_cast<size_t>(ri)];
  const auto Jl = ev.Jl.template leftCols<D>();
  for (int k = 0; k < res.num_globals; ++k) {
    const GlobalBlock& gb = globals_[static_cast<size_t>(res.globals[k])];
    const int og = gb.reduced_offset, tg = gb.tangent;
    const auto Jg = cur_.lm_global[static_cast<size_t>(res.global_jacobians + k)].leftCols(tg);
    Hpp_.block(og, og, tg, tg).noalias() += Jg.transpose() * Jg;
    gp_.segment(og, tg).noalias() += Jg.transpose() * ev.r;
    u_[res_touch_[kTouchSlots * static_cast<size_t>(ri) + 2 + k]].topLeftCorner(tg, D).noalias() +=
        Jg.transpose() * Jl;
    if (res.anchor >= 0) {
      const int a = global_dim_ + 15 * res.anchor, o = global_dim_ + 15 * res.observer;
      Hpp_.block(a, og, 6, tg).noalias() += ev.Ja.transpose() * Jg;
      Hpp_.block(o, og, 6, tg).noalias() += ev.Jo.transpose() * Jg;
    }
    for (int m = 0; m < k; ++m) {
      const GlobalBlock& gm = globals_[static_cast<size_t>(res.globals[m])];
      const auto Jm = cur_.lm_global[static_cast<size_t>(res.global_jacobians + m)].leftCols(gm.tangent);
      if (og > gm.reduced_offset) {
        Hpp_.block(og, gm.reduced_offset, tg, gm.tangent).noalias() += Jg.transpose() * Jm;
      } else {
        Hpp_.block(gm.reduced_offset, og, gm.tangent, tg).noalias() += Jm.transpose() * Jg;
      }
    }
  }
}

void WindowSolver::linearize() {
  Hpp_.setZero();
  gp_.setZero();
  if (dim_ == 3) {
    linearizeLandmarks<3>();
  } else {
    linearizeLandmarks<1>();
  }
  for (const StateResidual& res : state_res_) {
    const double* r = cur_.state.data() + res.offset;
    const double* J = r + res.rows;
    int col1 = 0;
    for (int b1 = 0; b1 < res.num_blocks; ++b1) {
      const int t1 = tangentSize(res.blocks[b1]), o1 = reducedOffset(res.blocks[b1]);
      const ConstColMap J1(J + static_cast<ptrdiff_t>(col1) * res.rows, res.rows, t1);
      gp_.segment(o1, t1).noalias() += J1.transpose() * Eigen::Map<const Eigen::VectorXd>(r, res.rows);
      int col2 = 0;
      for (int b2 = 0; b2 < res.num_blocks; ++b2) {
        const int t2 = tangentSize(res.blocks[b2]), o2 = reducedOffset(res.blocks[b2]);
        if (o1 >= o2) {
          const ConstColMap J2(J + static_cast<ptrdiff_t>(col2) * res.rows, res.rows, t2);
          Hpp_.block(o1, o2, t1, t2).noalias() += J1.transpose().lazyProduct(J2);  // small: no GEMM dispatch
        }
        col2 += t2;
      }
      col1 += t1;
    }
  }
  // Priors: tangent Jacobian J_p·D with D = blockdiag(I, J_r⁻¹(θ)) per pose block, so
  // H += Dᵀ(J_pᵀJ_p)D and g += Dᵀ J_pᵀ r — O(n²) instead of a rank × n² product.
  for (const PriorTerm& t : priors_) {
    const MarginalizationPrior& p = *t.prior;
    const int np = p.tangentDim();
    ColMap A(prior_M_.data(), np, np);
    A = t.information();
    Eigen::Map<Eigen::VectorXd> g(prior_v_.data(), np);
    g.noalias() =
        p.J.transpose() * Eigen::Map<const Eigen::VectorXd>(cur_.prior_r.data() + t.r_offset, p.r0.size());
    size_t rot = t.rot_offset;
    for (size_t b = 0; b < t.blocks.size(); ++b) {
      if (!onPoseManifold(t.blocks[b])) continue;
      const Eigen::Matrix3d& D = cur_.prior_D[rot++];
      const int c = t.col[b] + 3;
      // A ← A D on columns c..c+2, then Dᵀ A on those rows (fixed-size temporaries only).
      for (int i = 0; i < np; ++i) {
        const Eigen::RowVector3d row = A.block<1, 3>(i, c) * D;
        A.block<1, 3>(i, c) = row;
      }
      const Eigen::Matrix3d Dt = D.transpose();
      for (int j = 0; j < np; ++j) {
        const Eigen::Vector3d col = Dt * A.block<3, 1>(c, j);
        A.block<3, 1>(c, j) = col;
      }
      const Eigen::Vector3d gc = Dt * g.segment<3>(c);
      g.segment<3>(c) = gc;
    }
    for (size_t b1 = 0; b1 < t.blocks.size(); ++b1) {
      const int t1 = tangentSize(t.blocks[b1]), o1 = t.reduced[b1];
      gp_.segment(o1, t1) += g.segment(t.col[b1], t1);
      for (size_t b2 = 0; b2 < t.blocks.size(); ++b2) {
        const int t2 = tangentSize(t.blocks[b2]), o2 = t.reduced[b2];
        if (o1 >= o2) Hpp_.block(o1, o2, t1, t2) += A.block(t.col[b1], t.col[b2], t1, t2);
      }
    }
  }
  linearized_ = true;
}

template <int D>
bool WindowSolver::invertLandmarkBlocks(const Eigen::VectorXd* lambda_l, double threshold) {
  using MatD = Eigen::Matrix<double, D, D>;
  const int M = numLandmarks();
  for (int i = 0; i < M; ++i) {
    MatD H = Hll_[i].topLeftCorner<D, D>();
    MatD W;
    if (lambda_l != nullptr) {
      H.diagonal() += lambda_l->segment<D>(D * i);
      if constexpr (D == 1) {
        W(0, 0) = 1.0 / H(0, 0);
      } else {
        const Eigen::LLT<MatD> llt(H);
        if (llt.info() != Eigen::Success) return false;
        W = llt.solve(MatD::Identity());
      }
      if (!W.allFinite()) return false;
    } else {
      W = thresholdedPseudoInverse<MatD>(H, threshold);  // as schurComplement
    }
    Wll_[i].topLeftCorner<D, D>() = W;
  }
  return true;
}

template <int D>
void WindowSolver::eliminateLandmarks(bool with_rhs) {
  // S −= u W uᵀ and rhs += u W g per landmark (3.188): a rank-D update of the observing poses'
  // 6×6 blocks (lower triangle).
  const int M = numLandmarks();
  for (int i = 0; i < M; ++i) {
    const Eigen::Matrix<double, D, D> W = Wll_[i].topLeftCorner<D, D>();
    const Eigen::Matrix<double, D, 1> g = gl_.segment<D>(D * i);
    for (int t1 = touch_begin_[i]; t1 < touch_begin_[i + 1]; ++t1) {
      const int k1 = touch_offset_[t1], d1 = touch_dim_[t1];
      const Eigen::Matrix<double, 6, D> uW = u_[t1].template leftCols<D>() * W;  // rows ≥ d1: zero
      if (d1 == 6) {
        if (with_rhs) rhs_.segment<6>(k1).noalias() += uW * g;
      } else if (with_rhs) {
        rhs_.segment(k1, d1).noalias() += uW.topRows(d1) * g;
      }
      for (int t2 = touch_begin_[i]; t2 < touch_begin_[i + 1]; ++t2) {
        const int k2 = touch_offset_[t2], d2 = touch_dim_[t2];
        if (k1 < k2) continue;
        if (d1 == 6 && d2 == 6) {
          S_.block<6, 6>(k1, k2).noalias() -= uW * u_[t2].template leftCols<D>().transpose();
        } else {
          S_.block(k1, k2, d1, d2).noalias() -= uW.topRows(d1) * u_[t2].template leftCols<D>().topRows(d2).transpose();
        }
      }
    }
  }
}

template <int D>
void WindowSolver::backSubstitute(const Eigen::VectorXd& dp, Eigen::VectorXd& dl) const {
  // δl_i = −W_i (g_i + Σ_k u_kᵀ δp_k).
  const int M = numLandmarks();
  for (int i = 0; i < M; ++i) {
    Eigen::Matrix<double, D, 1> s = gl_.segment<D>(D * i);
    for (int t = touch_begin_[i]; t < touch_begin_[i + 1]; ++t) {
      if (touch_dim_[t] == 6) {
        s.noalias() += u_[t].template leftCols<D>().transpose() * dp.segment<6>(touch_offset_[t]);
      } else {
        s.noalias() += u_[t].template leftCols<D>().topRows(touch_dim_[t]).transpose() *
                       dp.segment(touch_offset_[t], touch_dim_[t]);
      }
    }
    dl.segment<D>(D * i).noalias() = -(Wll_[i].topLeftCorner<D, D>() * s);
  }
}

bool WindowSolver::solveReduced(const Eigen::VectorXd& lambda_p, const Eigen::VectorXd& lambda_l,
                                Eigen::VectorXd& dp, Eigen::VectorXd& dl) {
  // [H_pp + Λ_p, H_pl; H_lp, H_ll + Λ_l] δ = −g with H_ll block-diagonal: eliminate each landmark
  // (3.188), S = H_pp + Λ_p − Σ_i u_i W_i u_iᵀ, rhs = −g_p + Σ_i u_i W_i g_i, W_i = (H_ll,i + Λ_i)⁻¹.
  S_ = Hpp_;
  S_.diagonal() += lambda_p;
  rhs_ = -gp_;
  const bool inverted =
      dim_ == 3 ? invertLandmarkBlocks<3>(&lambda_l, 0.0) : invertLandmarkBlocks<1>(&lambda_l, 0.0);
  if (!inverted) return false;
  if (dim_ == 3) {
    eliminateLandmarks<3>(true);
  } else {
    eliminateLandmarks<1>(true);
  }
  llt_.compute(S_);
  if (llt_.info() != Eigen::Success) return false;
  dp.resize(rhs_.size());
  dl.resize(dim_ * numLandmarks());
  dp = llt_.solve(rhs_);
  if (!dp.allFinite()) return false;
  if (dim_ == 3) {
    backSubstitute<3>(dp, dl);
  } else {
    backSubstitute<1>(dp, dl);
  }
  return true;
}

template <int D>
void WindowSolver::landmarkProducts(const Eigen::VectorXd& vp, const Eigen::VectorXd& vl, double& sq,
                                    double& dot_r) const {
  for (size_t i = 0; i < lm_res_.size(); ++i) {
    const LandmarkResidual& res = lm_res_[i];
    const LandmarkEval& ev = cur_.lm[i];
    Eigen::Vector2d Jv = ev.Jl.template leftCols<D>() * vl.segment<D>(D * res.landmark);
    if (res.anchor >= 0) {
      Jv.noalias() += ev.Ja * vp.segment<6>(global_dim_ + 15 * res.anchor);
      Jv.noalias() += ev.Jo * vp.segment<6>(global_dim_ + 15 * res.observer);
    }
    for (int k = 0; k < res.num_globals; ++k) {
      const GlobalBlock& gb = globals_[static_cast<size_t>(res.globals[k])];
      Jv.noalias() += cur_.lm_global[static_cast<size_t>(res.global_jacobians + k)].leftCols(gb.tangent) *
                      vp.segment(gb.reduced_offset, gb.tangent);
    }
    sq += Jv.squaredNorm();
    dot_r += Jv.dot(ev.r);
  }
}

void WindowSolver::jacobianProducts(const Eigen::VectorXd& vp, const Eigen::VectorXd& vl, double& sq,
                                    double& dot_r) {
  // Σ|J v|² and Σ rᵀ J v over every residual at the current linearization.
  sq = 0.0;
  dot_r = 0.0;
  if (dim_ == 3) {
    landmarkProducts<3>(vp, vl, sq, dot_r);
  } else {
    landmarkProducts<1>(vp, vl, sq, dot_r);
  }
  for (const StateResidual& res : state_res_) {
    const double* r = cur_.state.data() + res.offset;
    const double* J = r + res.rows;
    int col = 0;
    double Jv[32];
    Eigen::Map<Eigen::VectorXd> jv(Jv, res.rows);
    jv.setZero();
    for (int b = 0; b < res.num_blocks; ++b) {
      const int t = tangentSize(res.blocks[b]);
      jv.noalias() += ConstColMap(J + static_cast<ptrdiff_t>(col) * res.rows, res.rows, t) *
                      vp.segment(reducedOffset(res.blocks[b]), t);
      col += t;
    }
    sq += jv.squaredNorm();
    dot_r += jv.dot(Eigen::Map<const Eigen::VectorXd>(r, res.rows));
  }
  for (const PriorTerm& t : priors_) {
    const MarginalizationPrior& p = *t.prior;
    Eigen::Map<Eigen::VectorXd> w(prior_v_.data(), p.tangentDim());
    size_t rot = t.rot_offset;
    for (size_t b = 0; b < t.blocks.size(); ++b) {
      const int tb = tangentSize(t.blocks[b]);
      w.segment(t.col[b], tb) = vp.segment(t.reduced[b], tb);
      if (onPoseManifold(t.blocks[b]))
        w.segment<3>(t.col[b] + 3) = cur_.prior_D[rot++] * vp.segment<3>(t.reduced[b] + 3);
    }
    Eigen::Map<Eigen::VectorXd> Jv(prior_w_.data(), p.r0.size());
    Jv.noalias() = p.J * w;
    sq += Jv.squaredNorm();
    dot_r += Jv.dot(Eigen::Map<const Eigen::VectorXd>(cur_.prior_r.data() + t.r_offset, p.r0.size()));
  }
}

void WindowSolver::plus(const Eigen::VectorXd& dp, const Eigen::VectorXd& dl) {
  for (int k = 0; k < num_kf_; ++k) {
    const double* x = x_.data() + kStride * k;
    double* y = x_new_.data() + kStride * k;
    const int o = global_dim_ + 15 * k;
    pose_manifold_.Plus(x, dp.data() + o, y);
    for (int i = 0; i < 9; ++i) y[7 + i] = x[7 + i] + dp[o + 6 + i];
  }
  for (const GlobalBlock& gb : globals_) {
    const double* x = gx_.data() + gb.x_offset;
    double* y = gx_new_.data() + gb.x_offset;
    if (gb.manifold == BlockManifold::kPose) {
      pose_manifold_.Plus(x, dp.data() + gb.reduced_offset, y);
    } else {
      for (int i = 0; i < gb.tangent; ++i) y[i] = x[i] + dp[gb.reduced_offset + i];
    }
  }
  for (size_t i = 0; i < landmarks_.size(); ++i)
    landmarks_new_[i] = landmarks_[i] + dl[static_cast<Eigen::Index>(i)];
}

const Eigen::MatrixXd& WindowSolver::reducedInformation(double landmark_information_threshold) {
  S_ = Hpp_;
  if (dim_ == 3) {
    invertLandmarkBlocks<3>(nullptr, landmark_information_threshold);
    eliminateLandmarks<3>(false);
  } else {
    invertLandmarkBlocks<1>(nullptr, landmark_information_threshold);
    eliminateLandmarks<1>(false);
  }
  window_solver_detail::copyLowerToUpper(S_);
  return S_;
}

Status WindowSolver::latestCovariance(double landmark_information_threshold,
                                      Eigen::Matrix<double, 15, 15>& cov, Eigen::MatrixXd* global_cov) {
  const int n = reducedDim();
  if (num_kf_ < 1) return Status::Error("WindowSolver::latestCovariance: no keyframe");
  C_ = reducedInformation(landmark_information_threshold);
  // Jacobi scaling C̃ = D^-½ C D^-½ (covariance.cpp: the window mixes ~1e11 bias weights with
  // ~1e-4 weak directions), then (C⁻¹)_22 = D_22^-½ L_22^-ᵀ L_22^-1 D_22^-½ with C̃ = L Lᵀ.
  scale_p_.resize(n);
  for (int j = 0; j < n; ++j) {
    if (!(C_(j, j) > 0.0))
      return Status::Error("WindowSolver::latestCovariance: information is not positive definite");
    scale_p_[j] = 1.0 / std::sqrt(C_(j, j));
  }
  for (int c = 0; c < n; ++c) {
    for (int r = c; r < n; ++r) C_(r, c) *= scale_p_[r] * scale_p_[c];
  }
  llt_.compute(C_);
  if (llt_.info() != Eigen::Success) {
    return Status::Error("WindowSolver::latestCovariance: information is not positive definite");
  }
  const Eigen::Matrix<double, 15, 15> L22 =
      llt_.matrixLLT().bottomRightCorner<15, 15>().triangularView<Eigen::Lower>();
  Eigen::Matrix<double, 15, 15> W = Eigen::Matrix<double, 15, 15>::Identity();
  L22.triangularView<Eigen::Lower>().solveInPlace(W);
  W = W * scale_p_.tail<15>().asDiagonal();
  cov.noalias() = W.transpose() * W;
  if (global_cov != nullptr) {
    // (C⁻¹)_gg = D_g^-½ (C̃⁻¹)_gg D_g^-½ with the global blocks first: C̃ X = [I_g; 0], top g rows.
    global_cov->resize(global_dim_, global_dim_);
    if (global_dim_ > 0) {
      Eigen::MatrixXd X = Eigen::MatrixXd::Identity(n, global_dim_);
      llt_.solveInPlace(X);
      const auto s = scale_p_.head(global_dim_).asDiagonal();
      *global_cov = s * X.topRows(global_dim_) * s;
    }
  }
  return Status::Ok();
}

Result<double> WindowSolver::cost() {
  prepare();
  if (!evaluate(x_.data(), landmarks_.data(), gx_.data(), false, cand_))
    return Status::Error("WindowSolver: evaluation failed");
  return cand_.cost;
}

}  // namespace msvio
