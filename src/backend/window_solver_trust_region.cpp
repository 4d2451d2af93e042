// WindowSolver: the trust-region loop and its two step strategies, Powell's dogleg and
// Levenberg–Marquardt (C.2), with the rules of Ceres' TrustRegionMinimizer. Problem assembly,
// evaluation, linearization and the reduced (Schur) solves: window_solver.cpp.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <utility>

#include "msvio/backend/window_solver.h"

namespace msvio {

namespace {

// Dogleg regularization of the Gauss–Newton solve (relative to the scaled diagonal), as in Ceres.
constexpr double kMinMu = 1e-8;
constexpr double kMaxMu = 1.0;
constexpr double kMuIncrease = 10.0;
constexpr int kMaxConsecutiveInvalidSteps = 5;

}  // namespace

double WindowSolver::landmarkDiagonal(int j) const {
  // Coordinate j is entry (j % d, j % d) of landmark j / d.
  return Hll_[static_cast<size_t>(j / dim_)](j % dim_, j % dim_);
}

void WindowSolver::dampingDiagonal(const WindowSolverOptions& options) {
  // Damping diagonal in the unscaled variables: clamp(s_j² H_jj) / s_j².
  const int n = reducedDim();
  const int M = dim_ * numLandmarks();
  diag_p_.resize(n);
  diag_l_.resize(M);
  for (int j = 0; j < n; ++j) {
    const double s2 = scale_p_[j] * scale_p_[j];
    diag_p_[j] = std::clamp(s2 * Hpp_(j, j), options.min_diagonal, options.max_diagonal) / s2;
  }
  for (int i = 0; i < M; ++i) {
    const double s2 = scale_l_[i] * scale_l_[i];
    diag_l_[i] = std::clamp(s2 * landmarkDiagonal(i), options.min_diagonal, options.max_diagonal) / s2;
  }
}

double WindowSolver::gradientMaxNorm() const {
  double m = gp_.size() > 0 ? gp_.lpNorm<Eigen::Infinity>() : 0.0;
  if (gl_.size() > 0) m = std::max(m, gl_.lpNorm<Eigen::Infinity>());
  return m;
}

double WindowSolver::stateNorm() const {
  double s = 0.0;
  for (double v : x_) s += v * v;
  for (double v : landmarks_) s += v * v;
  for (double v : gx_) s += v * v;
  return std::sqrt(s);
}

bool WindowSolver::doglegStep(const WindowSolverOptions& options, TrustRegionState& tr, double& step_norm_z) {
  if (!tr.reuse) {
    // Scaled space z = E δ with E_j = √(clamp(s_j² H_jj)) / s_j (Ceres: Jacobi scaling, then the
    // dogleg's own column norms).
    dampingDiagonal(options);
    e_p_ = diag_p_.cwiseSqrt();
    e_l_ = diag_l_.cwiseSqrt();
    gz_p_ = gp_.cwiseQuotient(e_p_);
    gz_l_ = gl_.cwiseQuotient(e_l_);
    tr.gz_norm = std::sqrt(gz_p_.squaredNorm() + gz_l_.squaredNorm());
    // Cauchy point along −g_z: α = |g_z|² / |J E⁻¹ g_z|².
    dp_ = gz_p_.cwiseQuotient(e_p_);
    dl_ = gz_l_.cwiseQuotient(e_l_);
    double sq = 0.0, unused = 0.0;
    jacobianProducts(dp_, dl_, sq, unused);
    tr.alpha = sq > 0.0 ? tr.gz_norm * tr.gz_norm / sq : 0.0;
    // Gauss–Newton point with a small regularization μ E².
    bool solved = false;
    while (!solved && tr.mu <= kMaxMu) {
      lambda_p_ = tr.mu * diag_p_;
      lambda_l_ = tr.mu * diag_l_;
      solved = solveReduced(lambda_p_, lambda_l_, gn_p_, gn_l_);
      if (!solved) tr.mu *= kMuIncrease;
    }
    if (!solved) return false;
    gn_p_.array() *= e_p_.array();  // to z
    gn_l_.array() *= e_l_.array();
    tr.reuse = true;
  }
  // Traditional dogleg in z (C.2).
  const double radius = tr.radius, alpha = tr.alpha, gz_norm = tr.gz_norm;
  const double gn_norm = std::sqrt(gn_p_.squaredNorm() + gn_l_.squaredNorm());
  if (gn_norm <= radius) {
    dp_ = gn_p_;
    dl_ = gn_l_;
    step_norm_z = gn_norm;
  } else if (alpha * gz_norm >= radius || alpha == 0.0) {
    const double f = -radius / gz_norm;
    dp_ = f * gz_p_;
    dl_ = f * gz_l_;
    step_norm_z = radius;
  } else {
    // a = −α g_z, b = GN; |a + β(b − a)| = radius, β ∈ [0, 1].
    const double a2 = alpha * alpha * gz_norm * gz_norm;
    const double ab = -alpha * (gz_p_.dot(gn_p_) + gz_l_.dot(gn_l_));
    const double b2 = gn_norm * gn_norm;
    const double c = ab - a2;              // aᵀ(b − a)
    const double d2 = b2 - 2.0 * ab + a2;  // |b − a|²
    const double disc = std::sqrt(std::max(c * c + d2 * (radius * radius - a2), 0.0));
    const double beta = c <= 0.0 ? (disc - c) / d2 : (radius * radius - a2) / (disc + c);
    dp_ = (1.0 - beta) * (-alpha) * gz_p_ + beta * gn_p_;
    dl_ = (1.0 - beta) * (-alpha) * gz_l_ + beta * gn_l_;
    step_norm_z = radius;
  }
  dp_.array() /= e_p_.array();  // back to δ
  dl_.array() /= e_l_.array();
  return true;
}

bool WindowSolver::levenbergMarquardtStep(const WindowSolverOptions& options, const TrustRegionState& tr) {
  // (H + D/radius) δ = −g with D the clamped, Jacobi-scaled diagonal.
  dampingDiagonal(options);
  lambda_p_ = diag_p_ / tr.radius;
  lambda_l_ = diag_l_ / tr.radius;
  return solveReduced(lambda_p_, lambda_l_, dp_, dl_);
}

void WindowSolver::updateTrustRegion(const WindowSolverOptions& options, TrustRegionState& tr,
                                     StepOutcome outcome, double quality, double step_norm_z) {
  const bool dogleg = options.trust_region == TrustRegionStrategy::kDogleg;
  switch (outcome) {
    case StepOutcome::kInvalid:  // the step could not be computed or predicts no decrease
      if (dogleg) {
        tr.mu *= kMuIncrease;
        tr.reuse = false;
      } else {
        tr.radius /= tr.decrease_factor;
        tr.decrease_factor *= 2.0;
      }
      break;
    case StepOutcome::kAccepted:
      if (dogleg) {
        if (quality < 0.25) tr.radius *= 0.5;
        if (quality > 0.75) tr.radius = std::max(tr.radius, 3.0 * step_norm_z);
        tr.radius = std::min(tr.radius, options.max_radius);
        tr.mu = std::max(kMinMu, 2.0 * tr.mu / kMuIncrease);
        tr.reuse = false;
      } else {
        const double t = 2.0 * quality - 1.0;
        tr.radius = std::min(options.max_radius, tr.radius / std::max(1.0 / 3.0, 1.0 - t * t * t));
        tr.decrease_factor = 2.0;
      }
      break;
    case StepOutcome::kRejected:
      if (dogleg) {
        tr.radius *= 0.5;
      } else {
        tr.radius /= tr.decrease_factor;
        tr.decrease_factor *= 2.0;
      }
      break;
  }
}

Result<WindowSolverSummary> WindowSolver::solve(const WindowSolverOptions& options) {
  prepare();
  const int n = reducedDim();
  const int M = dim_ * numLandmarks();  // landmark coordinates
  if (!evaluate(x_.data(), landmarks_.data(), gx_.data(), true, cur_)) {
    return Status::Error("WindowSolver: residual evaluation failed at the initial values");
  }
  linearize();
  WindowSolverSummary summary;
  summary.initial_cost = cur_.cost;

  // Jacobi scaling from the first linearization (Ceres: jacobi_scaling, computed once).
  scale_p_.resize(n);
  scale_l_.resize(M);
  for (int j = 0; j < n; ++j) scale_p_[j] = 1.0 / (1.0 + std::sqrt(std::max(Hpp_(j, j), 0.0)));
  for (int i = 0; i < M; ++i) scale_l_[i] = 1.0 / (1.0 + std::sqrt(std::max(landmarkDiagonal(i), 0.0)));
  if (gradientMaxNorm() <= options.gradient_tolerance) {
    summary.converged = true;
    summary.final_cost = cur_.cost;
    return summary;
  }

  const bool dogleg = options.trust_region == TrustRegionStrategy::kDogleg;
  TrustRegionState tr;
  tr.radius = options.initial_radius;
  tr.decrease_factor = 2.0;  // LM
  tr.mu = kMinMu;            // dogleg regularization
  tr.reuse = false;          // dogleg: GN and Cauchy points still valid
  int invalid = 0;
  dp_.resize(n);
  dl_.resize(M);
  const auto t_start = std::chrono::steady_clock::now();
  for (int iter = 1; iter <= options.max_iterations; ++iter) {
    if (options.max_time_s > 0.0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count() >=
            options.max_time_s) {
      break;
    }
    summary.iterations = iter;
    double step_norm_z = 0.0;
    bool valid = dogleg ? doglegStep(options, tr, step_norm_z) : levenbergMarquardtStep(options, tr);
    double model_change = 0.0;
    if (valid) {
      double sq = 0.0, dot_r = 0.0;
      jacobianProducts(dp_, dl_, sq, dot_r);
      model_change = -(dot_r + 0.5 * sq);
      valid = model_change > 0.0 && std::isfinite(model_change);
    }
    if (!valid) {
      if (++invalid >= kMaxConsecutiveInvalidSteps) break;
      updateTrustRegion(options, tr, StepOutcome::kInvalid, 0.0, 0.0);
      continue;
    }
    invalid = 0;
    const double step_norm = std::sqrt(dp_.squaredNorm() + dl_.squaredNorm());
    if (step_norm <= options.parameter_tolerance * (stateNorm() + options.parameter_tolerance)) {
      summary.converged = true;
      break;
    }
    plus(dp_, dl_);
    const bool evaluated = evaluate(x_new_.data(), landmarks_new_.data(), gx_new_.data(), true, cand_);
    const double cost_change = evaluated ? cur_.cost - cand_.cost : 0.0;
    const double quality = evaluated ? cost_change / model_change : -1.0;
    const bool function_converged =
        evaluated && std::abs(cost_change) <= options.function_tolerance * cur_.cost;
    if (quality > options.min_relative_decrease) {
      std::swap(x_, x_new_);
      std::swap(landmarks_, landmarks_new_);
      std::swap(gx_, gx_new_);
      std::swap(cur_, cand_);
      linearize();
      ++summary.successful_steps;
      updateTrustRegion(options, tr, StepOutcome::kAccepted, quality, step_norm_z);
      if (gradientMaxNorm() <= options.gradient_tolerance) {
        summary.converged = true;
        break;
      }
    } else {
      updateTrustRegion(options, tr, StepOutcome::kRejected, quality, step_norm_z);
    }
    if (function_converged) {
      summary.converged = true;
      break;
    }
  }
  summary.final_cost = cur_.cost;
  return summary;
}

}  // namespace msvio
