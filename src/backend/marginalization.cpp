#include "msvio/backend/marginalization.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "msvio/backend/manifold.h"
#include "msvio/core/so3.h"

namespace msvio {

ParameterBlockInfo makeBlockInfo(const double* address, BlockManifold manifold, int euclidean_size) {
  ParameterBlockInfo info;
  info.address = address;
  info.manifold = manifold;
  switch (manifold) {
    case BlockManifold::kQuaternion:
      info.ambient_size = 4;
      info.tangent_size = 3;
      break;
    case BlockManifold::kPose:
      info.ambient_size = 7;
      info.tangent_size = 6;
      break;
    case BlockManifold::kEuclidean:
      info.ambient_size = euclidean_size;
      info.tangent_size = euclidean_size;
      break;
  }
  return info;
}

LinearSystem linearSystemFromJacobian(const Eigen::MatrixXd& J, const Eigen::VectorXd& r) {
  LinearSystem sys;
  sys.H = J.transpose() * J;  // (3.205)
  sys.b = J.transpose() * r;  // (3.206)
  return sys;
}

LinearSystem schurComplement(const LinearSystem& sys, int m, double eps) {
  const int n = static_cast<int>(sys.H.rows());
  const int k = n - m;
  LinearSystem out;
  if (m == 0) return sys;
  const Eigen::MatrixXd H_mm = 0.5 * (sys.H.topLeftCorner(m, m) + sys.H.topLeftCorner(m, m).transpose());
  // Fast path: a well-conditioned H_mm (every Cholesky pivot far above ε; a pivot bounds the
  // smallest eigenvalue from above, the 1e6 margin covers the usual gap) is inverted by LLT, which
  // equals the pseudo-inverse below whenever no eigenvalue is at or under ε.
  Eigen::LLT<Eigen::MatrixXd> llt(H_mm);
  if (llt.info() == Eigen::Success && llt.matrixLLT().diagonal().array().square().minCoeff() > 1e6 * eps) {
    const Eigen::MatrixXd X = llt.solve(sys.H.topRightCorner(m, k));  // H_mm^-1 H_mr
    out.H = sys.H.bottomRightCorner(k, k) - sys.H.bottomLeftCorner(k, m) * X;  // (3.188)
    out.H = 0.5 * (out.H + out.H.transpose());
    out.b = sys.b.tail(k) - X.transpose() * sys.b.head(m);  // (3.189)
    return out;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(H_mm);
  const Eigen::VectorXd& lam = es.eigenvalues();
  Eigen::VectorXd inv_lam(m);
  for (int i = 0; i < m; ++i) inv_lam[i] = lam[i] > eps ? 1.0 / lam[i] : 0.0;
  // H_rm H_mm^+ = (H_rm V) D^+ V^T.
  const Eigen::MatrixXd HrmV = sys.H.bottomLeftCorner(k, m) * es.eigenvectors();
  const Eigen::MatrixXd K = (HrmV * inv_lam.asDiagonal()) * es.eigenvectors().transpose();
  out.H = sys.H.bottomRightCorner(k, k) - K * sys.H.topRightCorner(m, k);  // (3.188)
  out.H = 0.5 * (out.H + out.H.transpose());
  out.b = sys.b.tail(k) - K * sys.b.head(m);                                // (3.189)
  return out;
}

LinearPrior priorFromLinearSystem(const LinearSystem& sys, double eps) {
  const Eigen::MatrixXd H = 0.5 * (sys.H + sys.H.transpose());
  const int n_all = static_cast<int>(H.rows());
  // Fast path: when every eigenvalue exceeds ε — exactly when H − εI has a Cholesky factor — the
  // thresholding of (3.207) keeps the whole spectrum and any square root J_p with J_p^T J_p = H,
  // J_p^T r0 = b̃ gives the same prior cost. H = L L^T gives J_p = L^T, r0 = L^-1 b̃ at two
  // O(n³/3) factorizations instead of an O(9n³) eigendecomposition (bench: 2.3 → 0.3 ms for n = 135).
  if (eps >= 0.0 && n_all > 0) {
    Eigen::LLT<Eigen::MatrixXd> shifted(H - eps * Eigen::MatrixXd::Identity(n_all, n_all));
    if (shifted.info() == Eigen::Success) {
      Eigen::LLT<Eigen::MatrixXd> llt(H);
      if (llt.info() == Eigen::Success) {
        LinearPrior p;
        p.rank = n_all;
        p.J = llt.matrixU();
        p.r0 = llt.matrixL().solve(sys.b);
        p.min_kept_eigenvalue = eps;  // a lower bound only: the spectrum is not computed on this path
        return p;
      }
    }
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(H);  // (3.191)-(3.194)
  const Eigen::VectorXd& lam = es.eigenvalues();        // ascending
  const int n = static_cast<int>(lam.size());
  int first = 0;
  while (first < n && !(lam[first] > eps)) ++first;  // (3.207)-(3.208)
  LinearPrior p;
  p.rank = n - first;
  const Eigen::MatrixXd Vk = es.eigenvectors().rightCols(p.rank);
  const Eigen::ArrayXd s = lam.tail(p.rank).array().sqrt();
  p.J = s.matrix().asDiagonal() * Vk.transpose();                  // D^½ V^T
  p.r0 = (1.0 / s).matrix().asDiagonal() * (Vk.transpose() * sys.b);  // D^-½ V^T b̃
  p.min_kept_eigenvalue = p.rank > 0 ? lam[first] : 0.0;
  return p;
}

void blockMinus(const ParameterBlockInfo& info, const double* x, const double* x0, double* dx, Eigen::MatrixXd* D) {
  auto rotMinus = [](const double* q, const double* q0, double* d, Eigen::Ref<Eigen::MatrixXd> Dq) {
    const Eigen::Quaterniond e = Eigen::Map<const Eigen::Quaterniond>(q0).normalized().conjugate() *
                                 Eigen::Map<const Eigen::Quaterniond>(q).normalized();
    const Eigen::Vector3d th = logQuat(e);  // (3.209), exact
    Eigen::Map<Eigen::Vector3d> d_map(d);
    d_map = th;
    if (Dq.size() > 0) Dq = rightJacobianInverse(th);
  };
  if (D != nullptr) D->setIdentity(info.tangent_size, info.tangent_size);
  Eigen::MatrixXd none;
  switch (info.manifold) {
    case BlockManifold::kEuclidean:
      for (int i = 0; i < info.ambient_size; ++i) dx[i] = x[i] - x0[i];
      break;
    case BlockManifold::kQuaternion:
      if (D != nullptr) {
        rotMinus(x, x0, dx, *D);
      } else {
        rotMinus(x, x0, dx, none);
      }
      break;
    case BlockManifold::kPose:
      for (int i = 0; i < 3; ++i) dx[i] = x[i] - x0[i];
      if (D != nullptr) {
        rotMinus(x + 3, x0 + 3, dx + 3, D->bottomRightCorner(3, 3));
      } else {
        rotMinus(x + 3, x0 + 3, dx + 3, none);
      }
      break;
  }
}

MarginalizationFactor::MarginalizationFactor(std::shared_ptr<const MarginalizationPrior> prior)
    : prior_(std::move(prior)) {
  set_num_residuals(static_cast<int>(prior_->r0.size()));
  for (const auto& b : prior_->blocks) mutable_parameter_block_sizes()->push_back(b.ambient_size);
}

bool MarginalizationFactor::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  const MarginalizationPrior& p = *prior_;
  const int nr = static_cast<int>(p.r0.size());
  Eigen::VectorXd dx(p.tangentDim());
  std::vector<Eigen::MatrixXd> D(p.blocks.size());
  int off = 0;
  for (size_t k = 0; k < p.blocks.size(); ++k) {
    blockMinus(p.blocks[k], parameters[k], p.x0[k].data(), dx.data() + off, jacobians ? &D[k] : nullptr);
    off += p.blocks[k].tangent_size;
  }
  Eigen::Map<Eigen::VectorXd> r(residuals, nr);
  r = p.r0 + p.J * dx;  // (3.202)
  if (jacobians == nullptr) return true;
  off = 0;
  for (size_t k = 0; k < p.blocks.size(); ++k) {
    const ParameterBlockInfo& b = p.blocks[k];
    if (jacobians[k] != nullptr) {
      const Eigen::MatrixXd Jt = p.J.middleCols(off, b.tangent_size) * D[k];  // (3.203) through ⊟
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> Ja(jacobians[k], nr,
                                                                                             b.ambient_size);
      switch (b.manifold) {
        case BlockManifold::kEuclidean:
          Ja = Jt;
          break;
        case BlockManifold::kQuaternion: {
          const Eigen::Quaterniond q = Eigen::Map<const Eigen::Quaterniond>(parameters[k]).normalized();
          Ja = Jt * (4.0 * quaternionPlusJacobian(q).transpose());
          break;
        }
        case BlockManifold::kPose: {
          const Eigen::Quaterniond q = Eigen::Map<const Eigen::Quaterniond>(parameters[k] + 3).normalized();
          Ja.leftCols(3) = Jt.leftCols(3);
          Ja.rightCols(4) = Jt.rightCols(3) * (4.0 * quaternionPlusJacobian(q).transpose());
          break;
        }
      }
    }
    off += b.tangent_size;
  }
  return true;
}

int MarginalizationBuilder::findBlock(const double* address) const {
  for (size_t i = 0; i < blocks_.size(); ++i) {
    if (blocks_[i].address == address) return static_cast<int>(i);
  }
  return -1;
}

void MarginalizationBuilder::addParameterBlock(const ParameterBlockInfo& info) {
  if (findBlock(info.address) >= 0) return;
  blocks_.push_back(info);
  values_.push_back(Eigen::Map<const Eigen::VectorXd>(info.address, info.ambient_size));
}

Status MarginalizationBuilder::addCarriedResidualBlock(const ceres::CostFunction* cost,
                                                       const ceres::LossFunction* loss,
                                                       const std::vector<const double*>& blocks) {
  if (Status s = addResidualBlock(cost, loss, blocks); !s.ok()) return s;
  residuals_.back().carried = true;
  return Status::Ok();
}

Status MarginalizationBuilder::addResidualBlock(const ceres::CostFunction* cost, const ceres::LossFunction* loss,
                                                const std::vector<const double*>& blocks) {
  const auto& sizes = cost->parameter_block_sizes();
  if (sizes.size() != blocks.size()) {
    return Status::Errorf("MarginalizationBuilder: cost function has {} parameter blocks, {} given", sizes.size(),
                          blocks.size());
  }
  if (blocks.size() > 16) return Status::Error("MarginalizationBuilder: more than 16 parameter blocks in one residual");
  Residual res;
  res.rows = cost->num_residuals();
  res.num_blocks = static_cast<int>(blocks.size());
  const int nr = res.rows;
  size_t amb_total = 0, tan_total = 0;
  for (size_t k = 0; k < blocks.size(); ++k) {
    const int id = findBlock(blocks[k]);
    if (id < 0) return Status::Error("MarginalizationBuilder: residual uses an undeclared parameter block");
    if (blocks_[id].ambient_size != sizes[k]) {
      return Status::Errorf("MarginalizationBuilder: block size {} does not match the cost function's {}",
                            blocks_[id].ambient_size, sizes[k]);
    }
    res.ids[k] = id;
    amb_total += static_cast<size_t>(sizes[k]);
    tan_total += static_cast<size_t>(blocks_[id].tangent_size);
  }
  // Ambient Jacobians go to scratch_ (reused), r and the tangent Jacobians to the residual's buffer.
  scratch_.resize(amb_total * static_cast<size_t>(nr));
  res.data.resize(static_cast<size_t>(nr) * (1 + tan_total));
  double* r = res.data.data();
  double* jac_ptrs[16];
  size_t off = 0;
  for (size_t k = 0; k < blocks.size(); ++k) {
    jac_ptrs[k] = scratch_.data() + off;
    off += static_cast<size_t>(sizes[k]) * static_cast<size_t>(nr);
  }
  if (!cost->Evaluate(blocks.data(), r, jac_ptrs)) {
    return Status::Error("MarginalizationBuilder: residual evaluation failed");
  }
  Eigen::Map<Eigen::VectorXd> r_map(r, nr);
  double scale = 1.0;
  if (loss != nullptr) {
    double rho[3];
    loss->Evaluate(r_map.squaredNorm(), rho);
    scale = std::sqrt(std::max(rho[1], 0.0));
  }
  r_map *= scale;
  double* J = r + nr;
  for (size_t k = 0; k < blocks.size(); ++k) {
    const ParameterBlockInfo& info = blocks_[res.ids[k]];
    using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    const Eigen::Map<const RowMajor> Ja(jac_ptrs[k], nr, info.ambient_size);
    Eigen::Map<Eigen::MatrixXd> Jt(J, nr, info.tangent_size);
    // Tangent Jacobian J_a · PlusJacobian (manifold.h).
    if (info.manifold == BlockManifold::kEuclidean) {
      Jt = scale * Ja;
    } else if (info.manifold == BlockManifold::kPose) {
      const double* q = blocks[k] + 3;
      const Eigen::Matrix<double, 4, 3> P = quaternionPlusJacobian(Eigen::Quaterniond(q[3], q[0], q[1], q[2]));
      Jt.leftCols(3) = scale * Ja.leftCols(3);
      Jt.rightCols(3).noalias() = scale * (Ja.rightCols(4) * P);
    } else {
      const double* q = blocks[k];
      const Eigen::Matrix<double, 4, 3> P = quaternionPlusJacobian(Eigen::Quaterniond(q[3], q[0], q[1], q[2]));
      Jt.noalias() = scale * (Ja * P);
    }
    J += static_cast<ptrdiff_t>(nr) * info.tangent_size;
  }
  residuals_.push_back(std::move(res));
  return Status::Ok();
}

Status MarginalizationBuilder::addPrior(const MarginalizationPrior& prior) {
  DenseTerm term;
  const int n = prior.tangentDim();
  Eigen::VectorXd dx(n);
  std::vector<int> col(prior.blocks.size());
  std::vector<Eigen::Matrix3d> D(prior.blocks.size(), Eigen::Matrix3d::Identity());  // rotation part of ⊟'s Jacobian
  int off = 0;
  for (size_t k = 0; k < prior.blocks.size(); ++k) {
    const ParameterBlockInfo& b = prior.blocks[k];
    const int id = findBlock(b.address);
    if (id < 0) return Status::Error("MarginalizationBuilder::addPrior: prior block not declared");
    term.block_ids.push_back(id);
    col[k] = off;
    Eigen::MatrixXd Dk;
    blockMinus(b, b.address, prior.x0[k].data(), dx.data() + off, &Dk);
    if (b.manifold != BlockManifold::kEuclidean) D[k] = Dk.bottomRightCorner<3, 3>();
    off += b.tangent_size;
  }
  const Eigen::VectorXd r = prior.r0 + prior.J * dx;  // (3.202)
  // The tangent Jacobian is J_p·blockdiag(D): H = Dᵀ(J_pᵀJ_p)D, b = Dᵀ J_pᵀ r.
  term.H = prior.JtJ.rows() == n ? prior.JtJ : Eigen::MatrixXd(prior.J.transpose() * prior.J);
  term.b = prior.J.transpose() * r;
  for (size_t k = 0; k < prior.blocks.size(); ++k) {
    if (prior.blocks[k].manifold == BlockManifold::kEuclidean) continue;
    const int c = col[k] + (prior.blocks[k].manifold == BlockManifold::kPose ? 3 : 0);
    term.H.middleCols(c, 3) = (term.H.middleCols(c, 3) * D[k]).eval();
    term.H.middleRows(c, 3) = (D[k].transpose() * term.H.middleRows(c, 3)).eval();
    term.b.segment<3>(c) = (D[k].transpose() * term.b.segment<3>(c)).eval();
  }
  dense_.push_back(std::move(term));
  return Status::Ok();
}

template <int T>
void MarginalizationBuilder::eliminateUncoupledBlock(LinearSystem& sys, int i, const std::vector<int>& neighbours,
                                                     const std::vector<int>& offset, double eps) const {
  // H_aa −= H_ai H_ii⁺ H_ia and b_a −= H_ai H_ii⁺ b_i over the neighbours a of block i (3.188-3.189
  // restricted to the rows i touches), with the eigenvalue threshold of (3.207) in H_ii⁺.
  // T = block i's tangent size, assumed ≤ 9 for the neighbours (6-D poses here); 6×6 updates fixed-size.
  using MatT = Eigen::Matrix<double, T, T>;
  using Coupling = Eigen::Matrix<double, Eigen::Dynamic, T, 0, 9, T>;
  const int oi = offset[i];
  const MatT P = thresholdedPseudoInverse<MatT>(sys.H.block<T, T>(oi, oi), eps);
  const Eigen::Matrix<double, T, 1> b_i = sys.b.segment<T>(oi);
  for (int a : neighbours) {
    const int oa = offset[a], ta = blocks_[a].tangent_size;
    const Coupling K = sys.H.block(oa, oi, ta, T) * P;
    sys.b.segment(oa, ta).noalias() -= K * b_i;
    for (int c : neighbours) {
      const int oc = offset[c], tc = blocks_[c].tangent_size;
      if (ta == 6 && tc == 6) {
        sys.H.block<6, 6>(oa, oc).noalias() -= K.template topRows<6>() * sys.H.block<T, 6>(oi, oc);
      } else {
        sys.H.block(oa, oc, ta, tc).noalias() -= K * sys.H.block(oi, oc, T, tc);
      }
    }
  }
}

LinearSystem MarginalizationBuilder::assembleSystem(const std::vector<int>& offset, int n) const {
  LinearSystem sys;
  sys.H = Eigen::MatrixXd::Zero(n, n);
  sys.b = Eigen::VectorXd::Zero(n);
  for (const auto& res : residuals_) {
    const int nr = res.rows;
    const double* r = res.data.data();
    const Eigen::Map<const Eigen::VectorXd> r_map(r, nr);
    const double* Ja = r + nr;
    for (int a = 0; a < res.num_blocks; ++a) {
      const int ida = res.ids[static_cast<size_t>(a)];
      const int oa = offset[ida];
      const int ta = blocks_[ida].tangent_size;
      const Eigen::Map<const Eigen::MatrixXd> JA(Ja, nr, ta);
      sys.b.segment(oa, ta).noalias() += JA.transpose() * r_map;
      const double* Jc = r + nr;
      for (int c = 0; c < res.num_blocks; ++c) {
        const int idc = res.ids[static_cast<size_t>(c)];
        const int tc = blocks_[idc].tangent_size;
        const Eigen::Map<const Eigen::MatrixXd> JC(Jc, nr, tc);
        // Small blocks: a coefficient-wise product avoids the GEMM dispatch.
        sys.H.block(oa, offset[idc], ta, tc).noalias() += JA.transpose().lazyProduct(JC);
        Jc += static_cast<ptrdiff_t>(nr) * tc;
      }
      Ja += static_cast<ptrdiff_t>(nr) * ta;
    }
  }
  for (const auto& term : dense_) {
    int ca = 0;
    for (size_t a = 0; a < term.block_ids.size(); ++a) {
      const int ida = term.block_ids[a];
      const int ta = blocks_[ida].tangent_size;
      sys.b.segment(offset[ida], ta) += term.b.segment(ca, ta);
      int cc = 0;
      for (size_t c = 0; c < term.block_ids.size(); ++c) {
        const int idc = term.block_ids[c];
        const int tc = blocks_[idc].tangent_size;
        sys.H.block(offset[ida], offset[idc], ta, tc) += term.H.block(ca, cc, ta, tc);
        cc += tc;
      }
      ca += ta;
    }
  }
  return sys;
}

std::vector<int> MarginalizationBuilder::eliminateUncoupledBlocks(LinearSystem& sys, const std::vector<int>& order,
                                                                size_t num_marg_blocks,
                                                                const std::vector<int>& offset, double eps) const {
  const int nb = static_cast<int>(blocks_.size());
  // Stage 1: marginalized blocks that share no residual with each other (landmarks: each touches
  // only poses) make H_mm block-diagonal on them, so they are eliminated one block at a time on
  // their neighbours' rows only (exact, O(Σ neighbours²) instead of a dense (m×m) pseudo-inverse).
  // Smallest blocks are picked first so that the landmarks, not their anchor pose, go here.
  std::vector<std::vector<int>> neighbours(nb);
  auto link = [&neighbours](const int* ids, size_t count) {
    for (size_t x = 0; x < count; ++x) {
      for (size_t y = 0; y < count; ++y) {
        const int a = ids[x], c = ids[y];
        if (a != c && std::find(neighbours[a].begin(), neighbours[a].end(), c) == neighbours[a].end()) {
          neighbours[a].push_back(c);
        }
      }
    }
  };
  for (const auto& res : residuals_) link(res.ids.data(), static_cast<size_t>(res.num_blocks));
  for (const auto& term : dense_) link(term.block_ids.data(), term.block_ids.size());
  std::vector<int> by_size(order.begin(), order.begin() + static_cast<long>(num_marg_blocks));
  std::stable_sort(by_size.begin(), by_size.end(),
                   [this](int a, int c) { return blocks_[a].tangent_size < blocks_[c].tangent_size; });
  std::vector<int> stage1(nb, 0);
  // Fixed-size maths below for the block tangent sizes of this project (1, 3: landmarks, 6, 9);
  // blocks of other sizes, or with neighbours larger than 9, go to stage 2.
  auto stage1Size = [](int t) { return t == 1 || t == 3 || t == 6 || t == 9; };
  for (int i : by_size) {
    bool free = stage1Size(blocks_[i].tangent_size);
    for (int c : neighbours[i]) free = free && !stage1[c] && blocks_[c].tangent_size <= 9;
    stage1[i] = free ? 1 : 0;
  }
  for (size_t k = 0; k < num_marg_blocks; ++k) {
    const int i = order[k];
    if (!stage1[i]) continue;
    switch (blocks_[i].tangent_size) {  // fixed-size maths for the landmark blocks
      case 1:
        eliminateUncoupledBlock<1>(sys, i, neighbours[i], offset, eps);
        break;
      case 3:
        eliminateUncoupledBlock<3>(sys, i, neighbours[i], offset, eps);
        break;
      case 6:
        eliminateUncoupledBlock<6>(sys, i, neighbours[i], offset, eps);
        break;
      default:  // 9 (stage1Size)
        eliminateUncoupledBlock<9>(sys, i, neighbours[i], offset, eps);
        break;
    }
  }
  return stage1;
}

Result<MarginalizationPrior> MarginalizationBuilder::marginalize(const std::vector<const double*>& marginalized,
                                                                 const MarginalizationOptions& options) const {
  const int nb = static_cast<int>(blocks_.size());
  std::vector<int> is_marg(nb, 0);
  for (const double* a : marginalized) {
    const int id = findBlock(a);
    if (id < 0) return Status::Error("MarginalizationBuilder::marginalize: unknown block to marginalize");
    is_marg[id] = 1;
  }
  std::vector<int> used(nb, 0);
  auto checkTouches = [&](const int* ids, size_t count) {
    bool touches = false;
    for (size_t i = 0; i < count; ++i) {
      used[ids[i]] = 1;
      touches = touches || is_marg[ids[i]];
    }
    return touches;
  };
  for (const auto& res : residuals_) {
    if (!checkTouches(res.ids.data(), static_cast<size_t>(res.num_blocks)) && !res.carried) {
      return Status::Error("MarginalizationBuilder::marginalize: a residual touches no marginalized block (3.182)");
    }
  }
  for (const auto& term : dense_) {
    if (!checkTouches(term.block_ids.data(), term.block_ids.size())) {
      return Status::Error("MarginalizationBuilder::marginalize: a prior touches no marginalized block (3.182)");
    }
  }
  // Column order: marginalized blocks first, then the kept ones, both in declaration order.
  std::vector<int> order;
  for (int i = 0; i < nb; ++i) {
    if (is_marg[i]) order.push_back(i);
  }
  const size_t num_marg_blocks = order.size();
  for (int i = 0; i < nb; ++i) {
    if (!is_marg[i] && used[i]) order.push_back(i);
  }
  std::vector<int> offset(nb, -1);
  int n = 0;
  for (size_t k = 0; k < order.size(); ++k) {
    offset[order[k]] = n;
    n += blocks_[order[k]].tangent_size;
  }
  LinearSystem sys = assembleSystem(offset, n);
  const double eps = options.eigenvalue_threshold;
  const std::vector<int> stage1 = eliminateUncoupledBlocks(sys, order, num_marg_blocks, offset, eps);
  // Stage 2: the remaining coordinates, marginalized ones first (3.188)-(3.189).
  std::vector<int> coords;
  coords.reserve(n);
  int m2 = 0;
  for (size_t k = 0; k < order.size(); ++k) {
    if (stage1[order[k]]) continue;
    for (int t = 0; t < blocks_[order[k]].tangent_size; ++t) coords.push_back(offset[order[k]] + t);
    if (k < num_marg_blocks) m2 += blocks_[order[k]].tangent_size;
  }
  LinearSystem rest;
  const int n2 = static_cast<int>(coords.size());
  rest.H.resize(n2, n2);
  rest.b.resize(n2);
  for (int a = 0; a < n2; ++a) {
    rest.b[a] = sys.b[coords[a]];
    for (int c = 0; c < n2; ++c) rest.H(a, c) = sys.H(coords[a], coords[c]);
  }
  LinearSystem reduced = schurComplement(rest, m2, eps);
  const LinearPrior lp = priorFromLinearSystem(reduced, eps);
  MarginalizationPrior prior;
  for (size_t k = num_marg_blocks; k < order.size(); ++k) {
    prior.blocks.push_back(blocks_[order[k]]);
    prior.x0.push_back(values_[order[k]]);
  }
  prior.J = lp.J;
  prior.r0 = lp.r0;
  // J^T J: the reduced H itself when the whole spectrum was kept (any square root J of H has
  // J^T J = H), else the thresholded V_k D_k V_k^T.
  if (lp.rank == static_cast<int>(reduced.H.rows())) {
    prior.JtJ = std::move(reduced.H);
  } else {
    prior.JtJ = lp.J.transpose() * lp.J;
  }
  if (prior.blocks.empty() || lp.rank == 0) {
    return Status::Error("MarginalizationBuilder::marginalize: nothing left to constrain");
  }
  return prior;
}

}  // namespace msvio
