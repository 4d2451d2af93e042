// WindowSolver: problem assembly — state and global blocks, landmarks, residuals, priors — and
// the per-solve bookkeeping (prepare). Evaluation and the solves: window_solver.cpp.
#include <algorithm>
#include <utility>

#include "msvio/backend/window_solver.h"
#include "window_solver_internal.h"

namespace msvio {

using window_solver_detail::copyLowerToUpper;

int WindowSolver::tangentSize(const SolverBlock& b) const {
  switch (b.kind) {
    case SolverBlock::Kind::kPose: return 6;
    case SolverBlock::Kind::kSpeedBias: return 9;
    case SolverBlock::Kind::kGlobal: break;
  }
  return globals_[static_cast<size_t>(b.index)].tangent;
}

int WindowSolver::ambientSize(const SolverBlock& b) const {
  switch (b.kind) {
    case SolverBlock::Kind::kPose: return 7;
    case SolverBlock::Kind::kSpeedBias: return 9;
    case SolverBlock::Kind::kGlobal: break;
  }
  return globals_[static_cast<size_t>(b.index)].ambient;
}

int WindowSolver::reducedOffset(const SolverBlock& b) const {
  switch (b.kind) {
    case SolverBlock::Kind::kPose: return global_dim_ + 15 * b.index;
    case SolverBlock::Kind::kSpeedBias: return global_dim_ + 15 * b.index + 6;
    case SolverBlock::Kind::kGlobal: break;
  }
  return globals_[static_cast<size_t>(b.index)].reduced_offset;
}

bool WindowSolver::onPoseManifold(const SolverBlock& b) const {
  return b.kind == SolverBlock::Kind::kPose ||
         (b.kind == SolverBlock::Kind::kGlobal &&
          globals_[static_cast<size_t>(b.index)].manifold == BlockManifold::kPose);
}

bool WindowSolver::validBlock(const SolverBlock& b) const {
  const int limit = b.kind == SolverBlock::Kind::kGlobal ? numGlobalBlocks() : num_kf_;
  return b.index >= 0 && b.index < limit;
}

size_t WindowSolver::poseBlockCount(const std::vector<SolverBlock>& blocks) const {
  return static_cast<size_t>(
      std::count_if(blocks.begin(), blocks.end(), [this](const SolverBlock& b) { return onPoseManifold(b); }));
}

const double* WindowSolver::value(const double* x, const double* g, const SolverBlock& b) const {
  switch (b.kind) {
    case SolverBlock::Kind::kPose: return x + kStride * b.index;
    case SolverBlock::Kind::kSpeedBias: return x + kStride * b.index + 7;
    case SolverBlock::Kind::kGlobal: break;
  }
  return g + globals_[static_cast<size_t>(b.index)].x_offset;
}

const Eigen::Matrix<double, 4, 3>& WindowSolver::quaternionJacobian(const SolverBlock& b) const {
  return b.kind == SolverBlock::Kind::kGlobal ? global_plus_jac_[static_cast<size_t>(b.index)]
                                              : plus_jac_[static_cast<size_t>(b.index)];
}

WindowSolver::WindowSolver() = default;
WindowSolver::~WindowSolver() = default;

void WindowSolver::reset(int num_keyframes, int landmark_dim) {
  num_kf_ = std::max(num_keyframes, 0);
  dim_ = landmark_dim == 3 ? 3 : 1;
  x_.assign(static_cast<size_t>(kStride * num_kf_), 0.0);
  for (int k = 0; k < num_kf_; ++k) pose(k)[6] = 1.0;
  globals_.clear();
  global_dim_ = 0;
  gx_.clear();
  landmarks_.clear();
  lm_res_.clear();
  state_res_.clear();
  priors_.clear();
  linearized_ = false;
}

Result<int> WindowSolver::addGlobalBlock(const double* value, BlockManifold manifold, int euclidean_size) {
  if (!lm_res_.empty() || !state_res_.empty() || !priors_.empty()) {
    return Status::Error("WindowSolver::addGlobalBlock: global blocks must be added before any residual");
  }
  GlobalBlock b{manifold, 7, 6, static_cast<int>(gx_.size()), global_dim_};
  if (manifold == BlockManifold::kEuclidean) {
    if (euclidean_size < 1 || euclidean_size > kMaxGlobalSize) {
      return Status::Errorf(
          "WindowSolver::addGlobalBlock: a Euclidean global block has 1 to {} values, not {}", kMaxGlobalSize,
          euclidean_size);
    }
    b.ambient = b.tangent = euclidean_size;
  } else if (manifold != BlockManifold::kPose) {
    return Status::Error("WindowSolver::addGlobalBlock: only pose and Euclidean global blocks are supported");
  }
  gx_.insert(gx_.end(), value, value + b.ambient);
  global_dim_ += b.tangent;
  globals_.push_back(b);
  return static_cast<int>(globals_.size()) - 1;
}

bool WindowSolver::landmarkGlobalOk(int g) const {
  return g >= 0 && g < numGlobalBlocks() && globals_[static_cast<size_t>(g)].tangent <= kMaxGlobalTangent;
}

int WindowSolver::addLandmark(const double* value) {
  landmarks_.insert(landmarks_.end(), value, value + dim_);
  return numLandmarks() - 1;
}

Status WindowSolver::addLandmarkResidual(const ceres::CostFunction* cost, const ceres::LossFunction* loss,
                                         int anchor, int observer, int landmark, const std::vector<int>& globals) {
  const auto& sizes = cost->parameter_block_sizes();
  const size_t ng = globals.size();
  bool sizes_ok = cost->num_residuals() == 2 && sizes.size() == 3 + ng && sizes[0] == 7 && sizes[1] == 7 &&
                  sizes[2] == dim_ && ng <= static_cast<size_t>(kMaxGlobalsPerLandmarkResidual);
  for (size_t i = 0; sizes_ok && i < ng; ++i) {
    sizes_ok = landmarkGlobalOk(globals[i]) &&
               sizes[3 + i] == globals_[static_cast<size_t>(globals[i])].ambient &&
               (i == 0 || globals[i] != globals[0]);
  }
  if (!sizes_ok) {
    return Status::Errorf(
        "WindowSolver::addLandmarkResidual: expected 2 residuals over blocks (7, 7, {}) and {} distinct global "
        "blocks of matching sizes",
        dim_, ng);
  }
  if (anchor < 0 || anchor >= num_kf_ || observer < 0 || observer >= num_kf_ || landmark < 0 ||
      landmark >= numLandmarks()) {
    return Status::Error("WindowSolver::addLandmarkResidual: keyframe or landmark index out of range");
  }
  LandmarkResidual r{cost, loss, anchor, observer, landmark};
  r.num_globals = static_cast<int>(ng);
  for (size_t i = 0; i < ng; ++i) r.globals[i] = globals[i];
  lm_res_.push_back(r);
  return Status::Ok();
}

Status WindowSolver::addLandmarkOnlyResidual(const ceres::CostFunction* cost, const ceres::LossFunction* loss,
                                             int landmark, const std::vector<int>& globals) {
  const auto& sizes = cost->parameter_block_sizes();
  const size_t ng = globals.size();
  bool sizes_ok = cost->num_residuals() == 2 && sizes.size() == 1 + ng && sizes[0] == dim_ &&
                  ng <= static_cast<size_t>(kMaxGlobalsPerLandmarkResidual);
  for (size_t i = 0; sizes_ok && i < ng; ++i) {
    sizes_ok = landmarkGlobalOk(globals[i]) &&
               sizes[1 + i] == globals_[static_cast<size_t>(globals[i])].ambient &&
               (i == 0 || globals[i] != globals[0]);
  }
  if (!sizes_ok) {
    return Status::Errorf(
        "WindowSolver::addLandmarkOnlyResidual: expected 2 residuals over one block of {} and {} distinct global "
        "blocks of matching sizes",
        dim_, ng);
  }
  if (landmark < 0 || landmark >= numLandmarks()) {
    return Status::Error("WindowSolver::addLandmarkOnlyResidual: landmark index out of range");
  }
  LandmarkResidual r{cost, loss, -1, -1, landmark};
  r.num_globals = static_cast<int>(ng);
  for (size_t i = 0; i < ng; ++i) r.globals[i] = globals[i];
  lm_res_.push_back(r);
  return Status::Ok();
}

Status WindowSolver::addStateResidual(const ceres::CostFunction* cost, const ceres::LossFunction* loss,
                                      const std::vector<SolverBlock>& blocks) {
  const auto& sizes = cost->parameter_block_sizes();
  if (cost->num_residuals() > 32)
    return Status::Error("WindowSolver::addStateResidual: more than 32 residuals");
  if (blocks.empty() || blocks.size() > static_cast<size_t>(kMaxStateBlocks) ||
      sizes.size() != blocks.size()) {
    return Status::Errorf("WindowSolver::addStateResidual: {} blocks given for {} (at most {})",
                          blocks.size(), sizes.size(), kMaxStateBlocks);
  }
  StateResidual res{cost, loss, static_cast<int>(blocks.size()), {}, cost->num_residuals(), 0, 0};
  for (size_t i = 0; i < blocks.size(); ++i) {
    if (!validBlock(blocks[i]) || sizes[i] != ambientSize(blocks[i])) {
      return Status::Error("WindowSolver::addStateResidual: block out of range or of the wrong size");
    }
    res.blocks[i] = blocks[i];
    res.cols += tangentSize(blocks[i]);
  }
  res.offset = state_res_.empty()
                   ? 0
                   : state_res_.back().offset + static_cast<size_t>(state_res_.back().rows) *
                                                    static_cast<size_t>(state_res_.back().cols + 1);
  state_res_.push_back(res);
  return Status::Ok();
}

Status WindowSolver::addPrior(std::shared_ptr<const MarginalizationPrior> prior,
                              const std::vector<SolverBlock>& blocks) {
  if (!prior || blocks.size() != prior->blocks.size()) {
    return Status::Error("WindowSolver::addPrior: one state block per prior block needed");
  }
  PriorTerm t;
  int col = 0;
  for (size_t i = 0; i < blocks.size(); ++i) {
    const ParameterBlockInfo& info = prior->blocks[i];
    const bool ok = validBlock(blocks[i]) &&
                    (onPoseManifold(blocks[i]) ? info.manifold == BlockManifold::kPose
                                               : info.manifold == BlockManifold::kEuclidean &&
                                                     info.tangent_size == tangentSize(blocks[i]));
    if (!ok) return Status::Error("WindowSolver::addPrior: prior block does not match its state block");
    t.col.push_back(col);
    t.reduced.push_back(reducedOffset(blocks[i]));
    col += info.tangent_size;
  }
  if (col != prior->tangentDim()) return Status::Error("WindowSolver::addPrior: prior size mismatch");
  if (prior->JtJ.rows() != col) {
    t.JtJ = Eigen::MatrixXd::Zero(col, col);
    t.JtJ.selfadjointView<Eigen::Lower>().rankUpdate(prior->J.transpose());
    copyLowerToUpper(t.JtJ);
  }
  t.blocks = blocks;
  if (priors_.empty()) {
    t.r_offset = t.dx_offset = t.rot_offset = 0;
  } else {
    const PriorTerm& b = priors_.back();
    t.r_offset = b.r_offset + static_cast<size_t>(b.prior->r0.size());
    t.dx_offset = b.dx_offset + static_cast<size_t>(b.prior->tangentDim());
    t.rot_offset = b.rot_offset + poseBlockCount(b.blocks);
  }
  t.prior = std::move(prior);
  priors_.push_back(std::move(t));
  return Status::Ok();
}

void WindowSolver::prepare() {
  const int M = numLandmarks();
  // Residuals of each landmark in insertion order (counting sort), and the distinct state blocks
  // (poses, globals) they touch.
  res_begin_.assign(static_cast<size_t>(M) + 1, 0);
  for (const auto& r : lm_res_) ++res_begin_[static_cast<size_t>(r.landmark) + 1];
  for (int i = 0; i < M; ++i) res_begin_[i + 1] += res_begin_[i];
  res_index_.resize(lm_res_.size());
  {
    std::vector<int>& fill = scratch_int_;
    fill.assign(res_begin_.begin(), res_begin_.end() - 1);
    for (size_t k = 0; k < lm_res_.size(); ++k) res_index_[fill[lm_res_[k].landmark]++] = static_cast<int>(k);
  }
  touch_begin_.assign(static_cast<size_t>(M) + 1, 0);
  touch_offset_.clear();
  touch_dim_.clear();
  res_touch_.assign(kTouchSlots * lm_res_.size(), -1);
  int num_global_jacobians = 0;
  for (auto& r : lm_res_) {
    r.global_jacobians = r.num_globals > 0 ? num_global_jacobians : -1;
    num_global_jacobians += r.num_globals;
  }
  for (int i = 0; i < M; ++i) {
    touch_begin_[i] = static_cast<int>(touch_offset_.size());
    for (int j = res_begin_[i]; j < res_begin_[i + 1]; ++j) {
      const LandmarkResidual& r = lm_res_[res_index_[j]];
      for (int slot = 0; slot < kTouchSlots; ++slot) {
        SolverBlock b;
        if (slot < 2) {
          if (r.anchor < 0) continue;  // on the landmark (and globals) alone
          b = SolverBlock::pose(slot == 0 ? r.anchor : r.observer);
        } else {
          if (slot - 2 >= r.num_globals) break;
          b = SolverBlock::global(r.globals[slot - 2]);
        }
        const int offset = reducedOffset(b);
        int t = touch_begin_[i];
        while (t < static_cast<int>(touch_offset_.size()) && touch_offset_[t] != offset) ++t;
        if (t == static_cast<int>(touch_offset_.size())) {
          touch_offset_.push_back(offset);
          touch_dim_.push_back(tangentSize(b));
        }
        res_touch_[kTouchSlots * static_cast<size_t>(res_index_[j]) + slot] = t;
      }
    }
  }
  touch_begin_[M] = static_cast<int>(touch_offset_.size());
  u_.resize(touch_offset_.size());

  size_t state_size = 0, max_amb = 0;
  for (const auto& r : state_res_) {
    state_size = r.offset + static_cast<size_t>(r.rows) * static_cast<size_t>(r.cols + 1);
    size_t amb = 0;
    for (int b = 0; b < r.num_blocks; ++b) amb += static_cast<size_t>(ambientSize(r.blocks[b]));
    max_amb = std::max(max_amb, amb * static_cast<size_t>(r.rows));
  }
  size_t prior_r = 0, prior_dx = 0, prior_rot = 0, max_np = 0;
  for (const auto& p : priors_) {
    prior_r = p.r_offset + static_cast<size_t>(p.prior->r0.size());
    prior_dx = p.dx_offset + static_cast<size_t>(p.prior->tangentDim());
    prior_rot = p.rot_offset + poseBlockCount(p.blocks);
    max_np = std::max(max_np, static_cast<size_t>(p.prior->tangentDim()));
  }
  for (Evaluation* e : {&cur_, &cand_}) {
    e->lm.resize(lm_res_.size());
    e->lm_global.resize(static_cast<size_t>(num_global_jacobians));
    e->state.resize(state_size);
    e->prior_r.resize(prior_r);
    e->prior_dx.resize(prior_dx);
    e->prior_D.resize(prior_rot);
  }
  amb_scratch_.resize(std::max<size_t>(max_amb, 1));
  prior_M_.resize(max_np * max_np);
  prior_v_.resize(max_np);
  prior_w_.resize(std::max(max_np, prior_r));
  const int n = reducedDim();
  Hpp_.resize(n, n);
  gp_.resize(n);
  gl_.resize(dim_ * M);
  Hll_.resize(static_cast<size_t>(M));
  Wll_.resize(static_cast<size_t>(M));
  plus_jac_.resize(static_cast<size_t>(num_kf_));
  global_plus_jac_.resize(globals_.size());
  x_new_.resize(x_.size());
  gx_new_.resize(gx_.size());
  landmarks_new_.resize(landmarks_.size());
}

}  // namespace msvio
