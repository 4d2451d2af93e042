// SlidingWindow: the optimization problem (Ceres or WindowSolver), the solves, the information
// matrix and the latest-state covariance (4.1). Bookkeeping and marginalization: sliding_window.cpp.
#include <ceres/ceres.h>

#include <Eigen/SparseCore>
#include <algorithm>
#include <chrono>

#include "msvio/backend/covariance.h"
#include "msvio/backend/factors/anchored_reprojection_factor.h"
#include "msvio/backend/factors/bias_prior.h"
#include "msvio/backend/factors/first_estimate.h"
#include "msvio/backend/factors/imu_factor.h"
#include "msvio/backend/factors/reprojection_factor.h"
#include "msvio/backend/manifold.h"
#include "msvio/backend/sliding_window.h"
#include "msvio/backend/window_solver.h"
#include "msvio/core/so3.h"
#include "sliding_window_internal.h"

namespace msvio {

Status SlidingWindow::buildProblem(Problem& p, const std::vector<Trail*>& trails, bool gauge_prior,
                                   WindowSolver* native) {
  const Eigen::Vector3d g_w(0, 0, -imu_options_.gravity_magnitude);
  const int num_kf = static_cast<int>(keyframes_.size());
  auto windowIndex = [this](const Keyframe* kf) {
    for (size_t k = 0; k < keyframes_.size(); ++k) {
      if (keyframes_[k].get() == kf) return static_cast<int>(k);
    }
    return -1;
  };
  auto address = [this](const KeyframeBlock& b) {
    Keyframe& kf = *keyframes_[static_cast<size_t>(b.keyframe)];
    return b.pose ? kf.pose : kf.sb;
  };
  // A residual on keyframe blocks: into the native solver (p keeps the cost function) or Ceres.
  auto addState = [&](std::unique_ptr<ceres::CostFunction> cost, const std::vector<KeyframeBlock>& blocks) {
    if (native != nullptr) {
      const Status s = native->addStateResidual(cost.get(), nullptr, blocks);
      p.owned.push_back(std::move(cost));
      return s;
    }
    std::vector<double*> ptrs;
    for (const auto& b : blocks) ptrs.push_back(address(b));
    p.state_residuals.push_back(p.problem->AddResidualBlock(cost.release(), nullptr, ptrs));
    return Status::Ok();
  };
  if (native != nullptr) {
    native->reset(num_kf, anchored_bearing_ ? 3 : 1);
    for (int k = 0; k < num_kf; ++k) {
      std::copy_n(keyframes_[k]->pose, 7, native->pose(k));
      std::copy_n(keyframes_[k]->sb, 9, native->speedBias(k));
    }
  } else {
    for (auto& kf : keyframes_) {
      p.problem->AddParameterBlock(kf->pose, 7, &p.pose_manifold);
      p.problem->AddParameterBlock(kf->sb, 9);
    }
  }
  for (int k = 1; k < num_kf; ++k) {
    Keyframe& kj = *keyframes_[k];
    Keyframe& ki = *keyframes_[k - 1];
    if (!kj.imu_from_prev) continue;
    if (kj.imu_from_prev->deltaT() > options_.max_imu_factor_dt_s) {
      ++p.num_long_imu_skipped;
      continue;
    }
    kj.imu_from_prev->repropagateIfNeeded(Eigen::Map<const Eigen::Vector3d>(ki.sb + 3),
                                          Eigen::Map<const Eigen::Vector3d>(ki.sb + 6));
    auto factor = ImuFactor::create(*kj.imu_from_prev, g_w);
    if (!factor.ok()) continue;
    if (Status s = addState(withFirstEstimates(std::move(*factor), {ki.pose, ki.sb, kj.pose, kj.sb}),
                            {{k - 1, true}, {k - 1, false}, {k, true}, {k, false}});
        !s.ok()) {
      return s;
    }
  }
  p.reprojection_loss.reset(makeReprojectionLoss(options_.cauchy_scale));
  p.landmark_values.clear();
  p.landmark_values.reserve(3 * trails.size());  // no reallocation below: the block addresses stay valid
  for (Trail* t : trails) {
    const TrailKey key(t->cam_id, t->id);
    const CameraCalibration& cam = cameras_[t->cam_id];
    const Eigen::Matrix2d sqrt_info = normalizedPlaneSqrtInfo(options_.pixel_noise_px, cam.fx, cam.fy);
    Keyframe* anchor = t->observers.front();
    const Eigen::Vector2d& h = anchor->obs.at(key);
    double* lm = p.landmark_values.data() + p.landmark_values.size();
    p.landmark_values.insert(p.landmark_values.end(), t->lm, t->lm + 3);
    p.landmark_trails.push_back(t);
    const int anchor_index = windowIndex(anchor);
    // Inverse-depth model (3.136): only ρ is a parameter; anchored bearing: all of λ, with the
    // anchor observation as a residual of its own.
    double* block = anchored_bearing_ ? lm : lm + 2;
    int landmark_index = -1;
    if (native != nullptr) {
      landmark_index = native->addLandmark(block);
      if (anchored_bearing_) {
        auto anchor_obs = std::make_unique<AnchorObservationFactor>(h, sqrt_info);
        if (Status s =
                native->addLandmarkOnlyResidual(anchor_obs.get(), p.reprojection_loss.get(), landmark_index);
            !s.ok()) {
          return s;
        }
        p.owned.push_back(std::move(anchor_obs));
      }
    } else {
      p.problem->AddParameterBlock(block, anchored_bearing_ ? 3 : 1);
      p.landmark_blocks.push_back(block);
      p.landmark_residuals.emplace_back();
      if (anchored_bearing_) {
        const ceres::ResidualBlockId id = p.problem->AddResidualBlock(
            new AnchorObservationFactor(h, sqrt_info), p.reprojection_loss.get(), block);
        p.landmark_residuals.back().push_back({id, anchor_index, -1});
      }
    }
    for (size_t j = 1; j < t->observers.size(); ++j) {
      const Eigen::Vector2d& z_j = t->observers[j]->obs.at(key);
      std::unique_ptr<ceres::CostFunction> factor;
      if (anchored_bearing_) {
        factor = std::make_unique<AnchoredReprojectionFactor>(z_j, cam.T_bc, cam.T_bc, sqrt_info);
      } else {
        factor = std::make_unique<ReprojectionFactor>(h, z_j, cam.T_bc, cam.T_bc, sqrt_info);
      }
      auto cost = withFirstEstimates(std::move(factor), {anchor->pose, t->observers[j]->pose, nullptr});
      const int observer_index = windowIndex(t->observers[j]);
      if (native != nullptr) {
        if (Status s = native->addLandmarkResidual(cost.get(), p.reprojection_loss.get(), anchor_index,
                                                   observer_index, landmark_index);
            !s.ok()) {
          return s;
        }
        p.owned.push_back(std::move(cost));
      } else {
        const ceres::ResidualBlockId id = p.problem->AddResidualBlock(
            cost.release(), p.reprojection_loss.get(), anchor->pose, t->observers[j]->pose, block);
        p.landmark_residuals.back().push_back({id, anchor_index, observer_index});
      }
      ++p.num_reprojection;
    }
  }
  for (const auto& prior : priors_) {
    if (native != nullptr) {
      std::vector<KeyframeBlock> blocks;
      for (const auto& b : prior->blocks) {
        KeyframeBlock kb{-1, true};
        for (int k = 0; k < num_kf; ++k) {
          if (b.address == keyframes_[k]->pose) kb = {k, true};
          if (b.address == keyframes_[k]->sb) kb = {k, false};
        }
        if (kb.keyframe < 0)
          return Status::Error("SlidingWindow: a marginalization prior holds a block outside the window");
        blocks.push_back(kb);
      }
      if (Status s = native->addPrior(prior, blocks); !s.ok()) return s;
      continue;
    }
    std::vector<double*> blocks;
    for (const auto& b : prior->blocks) blocks.push_back(const_cast<double*>(b.address));
    p.state_residuals.push_back(
        p.problem->AddResidualBlock(new MarginalizationFactor(prior), nullptr, blocks));
  }
  if (priors_.empty() && gauge_prior) {
    // Gauge prior on the first window pose at its value before this optimization (4.2.3).
    gauge_pose_ = keyframes_.front()->T_wb();
    if (Status s = addState(std::make_unique<GaugePriorFactor>(*gauge_pose_, options_.gauge), {{0, true}});
        !s.ok()) {
      return s;
    }
    if (options_.bias_prior.enabled()) {
      if (Status s = addState(
              std::make_unique<BiasPriorFactor>(bias_prior_acc_, bias_prior_gyro_, options_.bias_prior),
              {{0, false}});
          !s.ok()) {
        return s;
      }
    }
  }
  return Status::Ok();
}

Status SlidingWindow::solveCeres(const std::vector<Trail*>& trails, WindowSolveSummary& out) {
  Problem p(true);
  if (Status s = buildProblem(p, trails, true, nullptr); !s.ok()) return s;
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.trust_region_strategy_type = options_.trust_region == TrustRegionStrategy::kLevenbergMarquardt
                                     ? ceres::LEVENBERG_MARQUARDT
                                     : ceres::DOGLEG;
  so.max_num_iterations = options_.max_iterations;
  so.function_tolerance = options_.function_tolerance;
  so.parameter_tolerance = options_.parameter_tolerance;
  if (options_.max_solver_time_s > 0) so.max_solver_time_in_seconds = options_.max_solver_time_s;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  // Schur elimination order: the inverse depths (group 0, contiguous, so in trail order), then
  // each keyframe block in its own group in window order — never address order (deterministic).
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (double* d : p.landmark_blocks) ordering->AddElementToGroup(d, 0);
  int group = 1;
  for (auto& kf : keyframes_) {
    ordering->AddElementToGroup(kf->pose, group++);
    ordering->AddElementToGroup(kf->sb, group++);
  }
  so.linear_solver_ordering = ordering;
  ceres::Solver::Summary summary;
  ceres::Solve(so, p.problem.get(), &summary);
  if (!summary.IsSolutionUsable()) return Status::Error("SlidingWindow: solver failed: " + summary.message);
  for (size_t i = 0; i < p.landmark_trails.size(); ++i) {
    std::copy(p.landmark_values.begin() + 3 * i, p.landmark_values.begin() + 3 * i + 3, p.landmark_trails[i]->lm);
  }

  out.iterations = static_cast<int>(summary.iterations.size()) - 1;
  out.initial_cost = summary.initial_cost;
  out.final_cost = summary.final_cost;
  out.num_features = static_cast<int>(trails.size());
  out.num_reprojection = p.num_reprojection;
  out.num_long_imu_skipped = p.num_long_imu_skipped;
  out.solve_time_s = summary.total_time_in_seconds;

  // Latest-state covariance (4.1) from the final Jacobian — before any trail is removed:
  // the Schur complement of the inverse depths, then the newest keyframe's 15 states last.
  const auto t_cov = std::chrono::steady_clock::now();
  if (auto S = reducedStateInformation(p); S.ok()) {
    auto cov = blockCovariance(*S, static_cast<int>(S->cols()) - 15, 15);
    if (cov.ok()) {
      last_hessian_latest_cov_ = *cov;
      has_latest_cov_ = true;
    }
  }
  out.covariance_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_cov).count();
  return Status::Ok();
}

Status SlidingWindow::solveNative(const std::vector<Trail*>& trails, WindowSolveSummary& out) {
  if (!native_) native_ = std::make_unique<WindowSolver>();
  WindowSolver& solver = *native_;
  Problem p(false);
  if (Status s = buildProblem(p, trails, true, &solver); !s.ok()) return s;
  WindowSolverOptions so;
  so.trust_region = options_.trust_region;
  so.max_iterations = options_.max_iterations;
  so.function_tolerance = options_.function_tolerance;
  so.parameter_tolerance = options_.parameter_tolerance;
  so.max_time_s = options_.max_solver_time_s;
  auto summary = solver.solve(so);
  if (!summary.ok()) return Status::Error("SlidingWindow: solver failed: " + summary.status().message());
  for (size_t k = 0; k < keyframes_.size(); ++k) {
    std::copy_n(solver.pose(static_cast<int>(k)), 7, keyframes_[k]->pose);
    std::copy_n(solver.speedBias(static_cast<int>(k)), 9, keyframes_[k]->sb);
  }
  for (size_t i = 0; i < p.landmark_trails.size(); ++i) {
    const double* l = solver.landmark(static_cast<int>(i));
    if (anchored_bearing_) {
      std::copy_n(l, 3, p.landmark_trails[i]->lm);
    } else {
      p.landmark_trails[i]->lm[2] = l[0];
    }
  }
  out.iterations = summary->iterations;
  out.initial_cost = summary->initial_cost;
  out.final_cost = summary->final_cost;
  out.num_features = static_cast<int>(trails.size());
  out.num_reprojection = p.num_reprojection;
  out.num_long_imu_skipped = p.num_long_imu_skipped;
  // Latest-state covariance (4.1): the final linearization's reduced system (landmarks
  // eliminated, undamped), the newest keyframe's 15 states last.
  const auto t_cov = std::chrono::steady_clock::now();
  Eigen::Matrix<double, 15, 15> cov;
  if (solver.latestCovariance(options_.marginalization.eigenvalue_threshold, cov).ok()) {
    last_hessian_latest_cov_ = cov;
    has_latest_cov_ = true;
  }
  out.covariance_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_cov).count();
  return Status::Ok();
}

Result<Eigen::MatrixXd> SlidingWindow::hessian(Problem& p) const {
  if (!p.problem) return Status::Error("SlidingWindow::hessian: no Ceres problem");
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = p.landmark_blocks;
  for (const auto& kf : keyframes_) {
    eo.parameter_blocks.push_back(kf->pose);
    eo.parameter_blocks.push_back(kf->sb);
  }
  ceres::CRSMatrix crs;
  if (!p.problem->Evaluate(eo, nullptr, nullptr, nullptr, &crs)) {
    return Status::Error("SlidingWindow: Jacobian evaluation failed");
  }
  // H = JᵀJ from the sparse Jacobian (dense would cost O(rows · cols²)).
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(crs.values.size());
  for (int r = 0; r < crs.num_rows; ++r) {
    for (int i = crs.rows[r]; i < crs.rows[r + 1]; ++i) triplets.emplace_back(r, crs.cols[i], crs.values[i]);
  }
  Eigen::SparseMatrix<double> J(crs.num_rows, crs.num_cols);
  J.setFromTriplets(triplets.begin(), triplets.end());
  return Eigen::MatrixXd(Eigen::SparseMatrix<double>(J.transpose() * J));
}

std::unique_ptr<ceres::CostFunction> SlidingWindow::withFirstEstimates(
    std::unique_ptr<ceres::CostFunction> cost, const std::vector<const double*>& blocks) const {
  if (!options_.first_estimate_jacobians || priors_.empty()) return cost;
  std::vector<const double*> first(blocks.size(), nullptr);
  bool any = false;
  for (size_t i = 0; i < blocks.size(); ++i) {
    for (const auto& prior : priors_) {
      for (size_t b = 0; b < prior->blocks.size() && blocks[i] != nullptr; ++b) {
        if (prior->blocks[b].address == blocks[i]) {
          first[i] = prior->x0[b].data();
          any = true;
        }
      }
    }
  }
  if (!any) return cost;
  return std::make_unique<FirstEstimateCostFunction>(std::move(cost), std::move(first));
}

Result<Eigen::MatrixXd> SlidingWindow::reducedStateInformation(Problem& p) const {
  // Information of the keyframe states with the landmarks eliminated (3.188 with m = the
  // landmarks), built from the residual blocks' tangent Jacobians (robust loss applied as in the
  // solver): each landmark touches only the poses that observe it, so its elimination is a
  // low-rank update of those poses' blocks — O(Σ observers²) instead of forming and reducing the
  // full sparse JᵀJ (bench: the full path was ~40 % of one window optimization).
  const ceres::Problem& problem = *p.problem;
  const int num_kf = static_cast<int>(keyframes_.size());
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(15 * num_kf, 15 * num_kf);
  auto offsetOf = [this](const double* block) {
    for (size_t k = 0; k < keyframes_.size(); ++k) {
      if (block == keyframes_[k]->pose) return static_cast<int>(15 * k);
      if (block == keyframes_[k]->sb) return static_cast<int>(15 * k + 6);
    }
    return -1;
  };
  using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  std::vector<double*> blocks;
  std::vector<RowMatrix> J;
  std::vector<double*> jac;
  std::vector<int> offsets;
  double cost = 0.0;
  for (ceres::ResidualBlockId id : p.state_residuals) {
    problem.GetParameterBlocksForResidualBlock(id, &blocks);
    const int rows = problem.GetCostFunctionForResidualBlock(id)->num_residuals();
    J.resize(blocks.size());
    jac.resize(blocks.size());
    offsets.resize(blocks.size());
    for (size_t k = 0; k < blocks.size(); ++k) {
      offsets[k] = offsetOf(blocks[k]);
      if (offsets[k] < 0)
        return Status::Error("SlidingWindow: a state residual uses a block outside the window");
      J[k].resize(rows, problem.ParameterBlockTangentSize(blocks[k]));
      jac[k] = J[k].data();
    }
    if (!problem.EvaluateResidualBlock(id, true, &cost, nullptr, jac.data())) {
      return Status::Error("SlidingWindow: residual evaluation failed (covariance)");
    }
    for (size_t a = 0; a < blocks.size(); ++a) {
      for (size_t c = 0; c < blocks.size(); ++c) {
        S.block(offsets[a], offsets[c], J[a].cols(), J[c].cols()).noalias() += J[a].transpose() * J[c];
      }
    }
  }
  // Landmarks: 1-D (inverse depth) or 3-D (anchored bearing). Each touches only the poses that
  // observe it, so its elimination is a rank-ld update of those poses' blocks (3.188).
  using LandmarkJacobian = Eigen::Matrix<double, 2, Eigen::Dynamic, Eigen::RowMajor, 2, 3>;
  using SmallMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 3, 3>;
  using PoseLandmarkBlock = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, 3>;
  Eigen::Matrix<double, 2, 6, Eigen::RowMajor> Ja, Jo;
  LandmarkJacobian Jl;
  double* jac3[3] = {Ja.data(), Jo.data(), nullptr};
  std::vector<PoseLandmarkBlock> u(num_kf);  // H_pose,landmark of the current landmark
  std::vector<int> touched;
  const double eps = options_.marginalization.eigenvalue_threshold;
  for (size_t i = 0; i < p.landmark_residuals.size(); ++i) {
    const int ld = problem.ParameterBlockTangentSize(p.landmark_blocks[i]);
    Jl.resize(2, ld);
    SmallMatrix H_ll = SmallMatrix::Zero(ld, ld);
    touched.clear();
    auto touch = [&](int k) {
      if (std::find(touched.begin(), touched.end(), k) == touched.end()) {
        touched.push_back(k);
        u[k].setZero(6, ld);
      }
    };
    for (const auto& r : p.landmark_residuals[i]) {
      if (r.observer < 0) {  // anchor residual: landmark only
        double* jl[1] = {Jl.data()};
        if (!problem.EvaluateResidualBlock(r.id, true, &cost, nullptr, jl)) {
          return Status::Error("SlidingWindow: residual evaluation failed (covariance)");
        }
        H_ll.noalias() += Jl.transpose() * Jl;
        continue;
      }
      jac3[2] = Jl.data();
      if (!problem.EvaluateResidualBlock(r.id, true, &cost, nullptr, jac3)) {
        return Status::Error("SlidingWindow: residual evaluation failed (covariance)");
      }
      const int a = 15 * r.anchor, o = 15 * r.observer;
      S.block<6, 6>(a, a).noalias() += Ja.transpose() * Ja;
      S.block<6, 6>(o, o).noalias() += Jo.transpose() * Jo;
      S.block<6, 6>(a, o).noalias() += Ja.transpose() * Jo;
      S.block<6, 6>(o, a).noalias() += Jo.transpose() * Ja;
      touch(r.anchor);
      touch(r.observer);
      H_ll.noalias() += Jl.transpose() * Jl;
      u[r.anchor].noalias() += Ja.transpose() * Jl;
      u[r.observer].noalias() += Jo.transpose() * Jl;
    }
    // Pseudo-inverse of H_ll (an unconstrained landmark direction contributes nothing).
    const SmallMatrix H_ll_inv = thresholdedPseudoInverse(H_ll, eps);
    for (int a : touched) {
      const PoseLandmarkBlock uH = u[a] * H_ll_inv;
      for (int c : touched) S.block<6, 6>(15 * a, 15 * c).noalias() -= uH * u[c].transpose();
    }
  }
  return S;
}

Result<WindowInformation> SlidingWindow::information(bool with_gauge_prior) {
  auto trails = selectTrails();
  if (!trails.ok()) return trails.status();
  Problem p(true);
  if (Status s = buildProblem(p, *trails, with_gauge_prior, nullptr); !s.ok()) return s;
  auto H = hessian(p);
  if (!H.ok()) return H.status();
  WindowInformation out;
  out.H = std::move(*H);
  out.num_landmark_params = 0;
  for (const double* block : p.landmark_blocks) out.num_landmark_params += p.problem->ParameterBlockTangentSize(block);
  return out;
}

}  // namespace msvio
