#include "msvio/selection/logdet_greedy.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <queue>

namespace msvio::selection {

namespace {

/// log det of the symmetric positive definite top-left k×k block of A, by an in-place Cholesky
/// (6.8)-(6.14) on the lower triangle; -inf when it is not positive definite.
double logdetInPlace(Eigen::MatrixXd& A, int k) {
  double s = 0.0;
  for (int j = 0; j < k; ++j) {
    double d = A(j, j);
    for (int p = 0; p < j; ++p) d -= A(j, p) * A(j, p);
    if (!(d > 0.0)) return -std::numeric_limits<double>::infinity();
    const double l = std::sqrt(d);
    A(j, j) = l;
    s += std::log(l);
    for (int i = j + 1; i < k; ++i) {
      double a = A(i, j);
      for (int p = 0; p < j; ++p) a -= A(i, p) * A(j, p);
      A(i, j) = a / l;
    }
  }
  return 2.0 * s;
}

}  // namespace

LogdetObjective::LogdetObjective(int dim, double sigma_imu_m)
    : LogdetObjective(Eigen::MatrixXd::Identity(dim, dim) / (sigma_imu_m * sigma_imu_m)) {}  // (6.3)

LogdetObjective::LogdetObjective(const Eigen::MatrixXd& M) {
  const Eigen::LLT<Eigen::MatrixXd> llt(M);  // (6.8)
  ok_ = llt.info() == Eigen::Success;
  L_ = llt.matrixL();
}

double LogdetObjective::value() const {
  // (6.14): log det M = 2 Σ log l_ii.
  return 2.0 * L_.diagonal().array().log().sum();
}

double LogdetObjective::gain(const Eigen::MatrixXd& U, double p, int first_row) const {
  const int k = static_cast<int>(U.cols());
  if (k == 0 || !(p > 0.0)) return 0.0;
  const int n = dim();
  assert(U.rows() == n && first_row >= 0 && first_row < n);
  const int d = n - first_row;  // L⁻¹U has the zero leading rows of U: solve with L's trailing block
  if (V_.rows() != n || V_.cols() < k) V_.resize(n, std::max<Eigen::Index>(k, V_.cols()));
  if (C_.rows() < k) C_.resize(k, k);
  // Matrix determinant lemma: det(M + p U Uᵀ) = det M · det(I + p Vᵀ V), V = L⁻¹ U, by forward
  // substitution column of L by column (contiguous; the problem is too small for blocked kernels).
  auto V = V_.topLeftCorner(d, k);
  V = std::sqrt(p) * U.bottomRows(d);
  for (int j = 0; j < d; ++j) {
    const int c = first_row + j;
    V.row(j) /= L_(c, c);
    const int below = d - j - 1;
    if (below > 0) V.bottomRows(below).noalias() -= L_.col(c).tail(below) * V.row(j);
  }
  for (int i = 0; i < k; ++i) {  // the lower half of I + Vᵀ V (all logdetInPlace reads)
    for (int j = 0; j <= i; ++j) C_(i, j) = V.col(i).dot(V.col(j));
    C_(i, i) += 1.0;
  }
  return std::max(0.0, logdetInPlace(C_, k));
}

void LogdetObjective::add(const Eigen::MatrixXd& U, double p, int first_row) {
  if (!(p > 0.0)) return;
  const int d = dim();
  const double s = std::sqrt(p);
  // M + p U Uᵀ = Σ of k rank-1 updates; each keeps L lower triangular with Givens-like steps, O(d²).
  for (Eigen::Index col = 0; col < U.cols(); ++col) {
    Eigen::VectorXd x = s * U.col(col);
    for (int j = first_row; j < d; ++j) {
      if (x(j) == 0.0) continue;
      const double l = L_(j, j);
      const double r = std::sqrt(l * l + x(j) * x(j));  // no under/overflow at these magnitudes
      const double c = r / l, sn = x(j) / l;
      L_(j, j) = r;
      const int below = d - j - 1;
      if (below > 0) {
        L_.col(j).tail(below) = (L_.col(j).tail(below) + sn * x.tail(below)) / c;
        x.tail(below) = c * x.tail(below) - sn * L_.col(j).tail(below);
      }
    }
  }
}

Eigen::MatrixXd LogdetObjective::matrix() const {
  const Eigen::MatrixXd L = L_.triangularView<Eigen::Lower>();
  return L * L.transpose();
}

GreedyResult greedySelect(LogdetObjective objective, const std::vector<TrailInformation>& candidates,
                          const std::vector<double>& weights, int count, bool lazy) {
  assert(candidates.size() == weights.size());
  GreedyResult out;
  const size_t n = candidates.size();
  const size_t picks = std::min(n, static_cast<size_t>(std::max(count, 0)));
  std::vector<char> taken(n, 0);
  auto evaluate = [&](size_t i) {
    ++out.evaluations;
    return objective.gain(candidates[i].U, weights[i], candidates[i].first_row);
  };
  if (!lazy) {
    // Alg. 1: every remaining candidate is evaluated for every pick (line 8).
    for (size_t it = 0; it < picks; ++it) {
      double best = -1.0;
      size_t best_i = n;
      for (size_t i = 0; i < n; ++i) {
        if (taken[i]) continue;
        const double g = evaluate(i);
        if (g > best) best = g, best_i = i;  // strict: equal gains keep the lower index
      }
      taken[best_i] = 1;
      objective.add(candidates[best_i].U, weights[best_i], candidates[best_i].first_row);
      out.chosen.push_back(best_i);
      out.gains.push_back(best);
    }
    out.value = objective.value();
    return out;
  }
  // Lazy greedy: a max-heap of (bound, index); bound = the gain when last evaluated, at pick
  // `stamp`. Submodularity makes a stale bound an upper bound of the fresh gain; the tolerance
  // covers rounding, so every candidate that could equal or beat the best fresh gain is evaluated.
  struct Entry {
    double bound;
    size_t index;
    size_t stamp;
  };
  auto before = [](const Entry& a, const Entry& b) {  // heap order: larger bound, then lower index
    return a.bound < b.bound || (a.bound == b.bound && a.index > b.index);
  };
  std::priority_queue<Entry, std::vector<Entry>, decltype(before)> heap(before);
  constexpr size_t kNever = std::numeric_limits<size_t>::max();
  for (size_t i = 0; i < n; ++i) heap.push({std::numeric_limits<double>::infinity(), i, kNever});
  std::vector<Entry> fresh;
  for (size_t it = 0; it < picks; ++it) {
    fresh.clear();
    double best = -1.0;
    size_t best_i = n;
    while (!heap.empty()) {
      const Entry& top = heap.top();
      if (best_i < n && top.bound < best - 1e-9 * std::max(1.0, best)) break;
      Entry e = top;
      heap.pop();
      if (e.stamp != it) e.bound = evaluate(e.index), e.stamp = it;
      if (e.bound > best || (e.bound == best && e.index < best_i)) best = e.bound, best_i = e.index;
      fresh.push_back(e);
    }
    for (const Entry& e : fresh) {
      if (e.index != best_i) heap.push(e);
    }
    objective.add(candidates[best_i].U, weights[best_i], candidates[best_i].first_row);
    out.chosen.push_back(best_i);
    out.gains.push_back(best);
  }
  out.value = objective.value();
  return out;
}

}  // namespace msvio::selection
