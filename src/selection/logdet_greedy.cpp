#include "msvio/selection/logdet_greedy.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <queue>

namespace msvio::selection {

namespace {

/// The kernels' arrays never overlap (distinct matrices, or distinct columns of one), but GCC does
/// not take block-scope __restrict as that promise: without this, it guards every short loop
/// below with a run-time overlap check and a scalar copy (instructions per loop entry). The same
/// operations either way.
#if defined(__clang__)
#define MSVIO_IVDEP _Pragma("clang loop vectorize(assume_safety)")
#elif defined(__GNUC__)
#define MSVIO_IVDEP _Pragma("GCC ivdep")
#else
#define MSVIO_IVDEP
#endif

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

LogdetObjective::LogdetObjective(const Eigen::MatrixXd& M) : M_(M) {
  const Eigen::LLT<Eigen::MatrixXd> llt(M);  // (6.8)
  ok_ = llt.info() == Eigen::Success;
  L_ = llt.matrixL();
  const Eigen::Index d = M.rows();
  if (ok_ && d > 0 && M == Eigen::MatrixXd::Identity(d, d) * M(0, 0)) isotropic_ = 1.0 / M(0, 0);
  if (ok_ && d > 0 && M.isDiagonal(0.0)) diagonal_inv_ = M.diagonal().cwiseInverse();
}

LogdetObjective LogdetObjective::poses(int keyframes, double sigma_p_m, double sigma_r_rad) {
  Eigen::VectorXd diag(6 * keyframes);
  for (int k = 0; k < keyframes; ++k) {
    diag.segment<3>(6 * k).setConstant(1.0 / (sigma_p_m * sigma_p_m));    // (6.3)
    diag.segment<3>(6 * k + 3).setConstant(1.0 / (sigma_r_rad * sigma_r_rad));
  }
  return LogdetObjective(Eigen::MatrixXd(diag.asDiagonal()));
}

double LogdetObjective::value() const {
  ensureFactor();
  // (6.14): log det M = 2 Σ log l_ii.
  return 2.0 * L_.diagonal().array().log().sum();
}

double LogdetObjective::gain(const Eigen::MatrixXd& U, double p, int first_row) const {
  const int k = static_cast<int>(U.cols());
  if (k == 0 || !(p > 0.0)) return 0.0;
  ensureFactor();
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
  if (!(p > 0.0) || U.cols() == 0) return;
  ensureFactor();
  const int d = dim();
  const double s = std::sqrt(p);
  M_.triangularView<Eigen::Lower>() += p * U * U.transpose();
  isotropic_ = 0.0;
  diagonal_inv_.resize(0);
  P_valid_ = false;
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

namespace {

/// log of a product of factors ≥ 1 (Cholesky diagonals of matrices ⪰ I), one log per ~1e200.
class LogProduct {
 public:
  void operator*=(double x) {
    prod_ *= x;
    if (prod_ > 1e200) sum_ += std::log(prod_), prod_ = 1.0;
  }
  double log() const { return sum_ + std::log(prod_); }

 private:
  double prod_ = 1.0, sum_ = 0.0;
};

/// log det of a symmetric positive definite 3×3 matrix (its lower triangle); -inf when it is not.
/// Cholesky by hand: Eigen's LLT costs more in its loops than in the arithmetic at 3 × 3.
double logdet3(const Eigen::Matrix3d& G) {
  const double l00 = G(0, 0);
  if (!(l00 > 0.0)) return -std::numeric_limits<double>::infinity();
  const double a10 = G(1, 0) / l00, a20 = G(2, 0) / l00;  // LDLᵀ: d0 = G00, l_i0 = G_i0 / d0
  const double d1 = G(1, 1) - a10 * G(1, 0);
  if (!(d1 > 0.0)) return -std::numeric_limits<double>::infinity();
  const double g21 = G(2, 1) - a20 * G(1, 0);
  const double d2 = G(2, 2) - a20 * G(2, 0) - g21 * g21 / d1;
  if (!(d2 > 0.0)) return -std::numeric_limits<double>::infinity();
  return std::log(l00 * d1 * d2);
}

}  // namespace

namespace {

/// In place: the lower Cholesky factor of the symmetric matrix whose lower triangle L holds
/// (right-looking, 6.8); the strict upper triangle is left as it was. False when not positive
/// definite.
/// Hand-rolled, as the kernels below: at d = 3n ≤ ~60 Eigen's blocked dynamic kernels spend more in
/// dispatch and packing than in arithmetic.
bool choleskyLowerInPlace(Eigen::MatrixXd& L) {
  const int d = static_cast<int>(L.rows());
  double* B = L.data();
  const Eigen::Index ld = L.outerStride();
  for (int j = 0; j < d; ++j) {
    double* cj = B + j * ld;
    if (!(cj[j] > 0.0)) return false;
    const double l = std::sqrt(cj[j]), inv = 1.0 / l;
    cj[j] = l;
    for (int i = j + 1; i < d; ++i) cj[i] *= inv;
    for (int c = j + 1; c < d; ++c) {
      const double f = cj[c];
      double* cc = B + c * ld;
      MSVIO_IVDEP
      for (int i = c; i < d; ++i) cc[i] -= cj[i] * f;
    }
  }
  return true;
}

}  // namespace

namespace {

/// The lower triangle of p F P Fᵀ into the column-major array B (leading dimension ld): the 2×2
/// blocks (a, b ≤ a) p F_a P_ab F_bᵀ, F_a the 2×S blocks (S = 3: positions, 6: poses) at rows[a].
/// Column pair b at once: R = P(lo:hi, rows[b] + 0..S) F_bᵀ over the contiguous rows lo..hi that
/// hold every later keyframe's block (rows fall with time; long axpy-free passes), then 2×2 dots.
/// `R` is a workspace of 2 ld_r doubles, ld_r ≥ P.rows().
template <int S>
void fillGainBlocks(const Eigen::MatrixXd& P, const Eigen::Matrix<double, 2, S>* F,
                    const std::vector<int>& rows, int m, double p, double* B, Eigen::Index ld, double* R,
                    Eigen::Index ld_r) {
  const double* __restrict Pd = P.data();
  const Eigen::Index lp = P.outerStride();
  const int lo = rows[static_cast<size_t>(m - 1)];
  for (int b = 0; b < m; ++b) {
    const int rb = rows[static_cast<size_t>(b)], hi = rb + S;
    const double* __restrict pb = Pd + rb * lp;
    for (int e = 0; e < 2; ++e) {
      double f[S];
      for (int s = 0; s < S; ++s) f[s] = p * F[b](e, s);
      double* __restrict r = R + e * ld_r;
      MSVIO_IVDEP
      for (int i = lo; i < hi; ++i) {
        double v = 0.0;
        for (int s = 0; s < S; ++s) v += f[s] * pb[i + s * lp];
        r[i] = v;
      }
    }
    const double* __restrict r0 = R;
    const double* __restrict r1 = R + ld_r;
    for (int a = b; a < m; ++a) {
      const int ra = rows[static_cast<size_t>(a)];
      // The 2 × 2 block F_a R(ra.., :), a column (two rows of F_a at once) per column of R.
      const Eigen::Vector2d u = F[a] * Eigen::Map<const Eigen::Matrix<double, S, 1>>(r0 + ra);
      const Eigen::Vector2d v = F[a] * Eigen::Map<const Eigen::Matrix<double, S, 1>>(r1 + ra);
      B[2 * a + 2 * b * ld] = u(0);
      B[2 * a + 1 + 2 * b * ld] = u(1);
      B[2 * a + (2 * b + 1) * ld] = v(0);  // (a = b: the upper entry, read by no pivot but kept finite)
      B[2 * a + 1 + (2 * b + 1) * ld] = v(1);
    }
  }
}

}  // namespace

namespace {

/// The general-P branch of LogdetObjective::gain (F: the 2 × S blocks [F_k, Fr_k] or F_k of t's
/// visible keyframes): the 2m × 2m blocks of p F P Fᵀ and the in-place LDLᵀ of [A, E; Eᵀ, 0] in B
/// (leading dimension ld, ≥ 2m + 3 rows), R a workspace of 2 ld_r doubles; det A multiplied into
/// det_A and Eᵀ A⁻¹ E into G. False when a pivot is not positive (rounding garbage).
template <int S>
bool generalGainKernel(const Eigen::MatrixXd& P, const Eigen::Matrix<double, 2, S>* F, const TrailInformation& t,
                       double p, double* B, Eigen::Index ld, double* R, Eigen::Index ld_r, LogProduct* det_A,
                       Eigen::Matrix3d* G) {
  const int m = static_cast<int>(t.F.size());
  const int q = 2 * m, N = q + 3;
  auto at = [B, ld](int i, int j) -> double& { return B[i + j * ld]; };
  fillGainBlocks<S>(P, F, t.rows, m, p, B, ld, R, ld_r);
  for (int a = 0; a < m; ++a) {
    at(2 * a, 2 * a) += 1.0;
    at(2 * a + 1, 2 * a + 1) += 1.0;
    for (int c = 0; c < 3; ++c) {  // the rows of Eᵀ (up to sign, which cancels)
      at(q + c, 2 * a) = t.F[static_cast<size_t>(a)](0, c);
      at(q + c, 2 * a + 1) = t.F[static_cast<size_t>(a)](1, c);
    }
  }
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) at(q + r, q + c) = 0.0;
  }
  // Right-looking block LDLᵀ with 2 × 2 pivots D_j (det A = Π det D_j), two pivots per pass over
  // the trailing columns: pivot j updates columns j + 2, j + 3 first (they hold pivot j + 2), then
  // each later column takes both updates in one loop, cc ← (cc − pivot j's) − pivot j + 2's — the
  // same operations in the same order as one pass per pivot, with half the loads and stores.
  int j = 0;
  for (; j < q; j += 4) {
    const double d00 = at(j, j), d10 = at(j + 1, j), d11 = at(j + 1, j + 1);
    const double det = d00 * d11 - d10 * d10;
    if (!(det > 0.0 && d00 > 0.0)) return false;  // cannot happen for A ⪰ I but for rounding garbage
    *det_A *= det;
    const double inv = 1.0 / det;
    const double i00 = d11 * inv, i10 = -d10 * inv, i11 = d00 * inv;  // D_j⁻¹
    const double* __restrict c0 = &at(0, j);
    const double* __restrict c1 = &at(0, j + 1);
    if (j + 2 >= q) {  // the last pivot alone: its update of E's trailing block
      for (int c = j + 2; c < N; ++c) {
        const double f0 = i00 * c0[c] + i10 * c1[c], f1 = i10 * c0[c] + i11 * c1[c];
        double* __restrict cc = &at(0, c);
        // From the even row at or above c (an entry of the upper triangle for odd c, finite and
        // never read): pairs of rows, no odd start.
        MSVIO_IVDEP
        for (int i = c & ~1; i < N; ++i) cc[i] -= c0[i] * f0 + c1[i] * f1;
      }
      break;
    }
    for (int c = j + 2; c < j + 4; ++c) {  // pivot j's update of pivot j + 2's columns
      const double f0 = i00 * c0[c] + i10 * c1[c], f1 = i10 * c0[c] + i11 * c1[c];
      double* __restrict cc = &at(0, c);
      MSVIO_IVDEP
      for (int i = j + 2; i < N; ++i) cc[i] -= c0[i] * f0 + c1[i] * f1;
    }
    const double e00 = at(j + 2, j + 2), e10 = at(j + 3, j + 2), e11 = at(j + 3, j + 3);
    const double det2 = e00 * e11 - e10 * e10;
    if (!(det2 > 0.0 && e00 > 0.0)) return false;
    *det_A *= det2;
    const double inv2 = 1.0 / det2;
    const double k00 = e11 * inv2, k10 = -e10 * inv2, k11 = e00 * inv2;  // D_{j+2}⁻¹
    const double* __restrict c2 = &at(0, j + 2);
    const double* __restrict c3 = &at(0, j + 3);
    for (int c = j + 4; c < N; ++c) {
      const double f0 = i00 * c0[c] + i10 * c1[c], f1 = i10 * c0[c] + i11 * c1[c];
      double* __restrict cc = &at(0, c);
      const int i0 = c & ~1;
      // Row c of pivot j + 2's columns after pivot j's update (c2[c] is updated in the loop below
      // only for c2 = cc, which never happens: c > j + 3).
      const double g0 = k00 * c2[c] + k10 * c3[c], g1 = k10 * c2[c] + k11 * c3[c];
      MSVIO_IVDEP
      for (int i = i0; i < N; ++i) cc[i] = (cc[i] - (c0[i] * f0 + c1[i] * f1)) - (c2[i] * g0 + c3[i] * g1);
    }
  }
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b <= a; ++b) (*G)(a, b) = (*G)(b, a) = -at(q + a, q + b);
  }
  return true;
}

}  // namespace

void LogdetObjective::ensureFactor() const {
  if (L_valid_) return;
  L_ = M_;
  ok_ = choleskyLowerInPlace(L_) && ok_;
  L_valid_ = true;
}

void LogdetObjective::refreshCovariance() const {
  if (P_valid_) return;
  ensureFactor();
  // P = M⁻¹ = L⁻ᵀ L⁻¹ (once per pick, not per candidate): the columns of W = L⁻¹ by forward
  // substitution on e_j (d³/6), W transposed, then P = Wᵀ W = Σ_i w_i w_iᵀ (w_i: row i of W), the
  // lower triangle column by column (d³/6). Contiguous axpys only.
  const int d = static_cast<int>(L_.rows());
  P_.setZero(d, d);
  A_.setZero(d, d);  // W
  W_.resize(d, d);   // Wᵀ
  const double* __restrict L = L_.data();
  const Eigen::Index ll = L_.outerStride();
  double* __restrict Wc = A_.data();
  const Eigen::Index lc = A_.outerStride();
  inv_diag_.resize(d);
  for (int k = 0; k < d; ++k) inv_diag_(k) = 1.0 / L[k + k * ll];  // no division in the chains below
  const double* __restrict inv = inv_diag_.data();
  int j = 0;
  for (; j + 1 < d; j += 2) {  // two columns at a time: independent chains sharing L's columns
    double* __restrict x = Wc + j * lc;
    double* __restrict y = x + lc;
    x[j] = inv[j];
    {
      const double* __restrict lk = L + j * ll;
      const double xk = x[j];
      MSVIO_IVDEP
      for (int i = j + 1; i < d; ++i) x[i] -= xk * lk[i];
    }
    y[j + 1] = 1.0;
    for (int k = j + 1; k < d; ++k) {
      const double xk = (x[k] *= inv[k]);
      const double yk = (y[k] *= inv[k]);
      const double* __restrict lk = L + k * ll;
      MSVIO_IVDEP
      for (int i = k + 1; i < d; ++i) {
        x[i] -= xk * lk[i];
        y[i] -= yk * lk[i];
      }
    }
  }
  for (; j < d; ++j) {
    double* __restrict x = Wc + j * lc;
    x[j] = 1.0;
    for (int k = j; k < d; ++k) {
      const double xk = (x[k] *= inv[k]);
      const double* __restrict lk = L + k * ll;
      MSVIO_IVDEP
      for (int i = k + 1; i < d; ++i) x[i] -= xk * lk[i];
    }
  }
  W_ = A_.transpose();
  double* __restrict Wt = W_.data();
  const Eigen::Index lw = W_.outerStride();
  double* __restrict P = P_.data();
  const Eigen::Index lp = P_.outerStride();
  int b = 0;
  for (; b + 1 < d; b += 2) {  // the lower triangle (a ≥ b) of columns b, b + 1, then mirrored
    double* __restrict p0 = P + b * lp;
    double* __restrict p1 = p0 + lp;
    {
      const double* __restrict w = Wt + b * lw;  // row b: only P(b, b) from it
      p0[b] += w[b] * w[b];
    }
    for (int i = b + 1; i < d; ++i) {
      const double* __restrict w = Wt + i * lw;  // row i of W: W(i, 0..i)
      const double f0 = w[b], f1 = w[b + 1];
      p0[b] += f0 * w[b];
      MSVIO_IVDEP
      for (int a = b + 1; a <= i; ++a) {
        p0[a] += f0 * w[a];
        p1[a] += f1 * w[a];
      }
    }
    for (int a = b + 1; a < d; ++a) P[b + a * lp] = p0[a];
    for (int a = b + 2; a < d; ++a) P[b + 1 + a * lp] = p1[a];
  }
  for (; b < d; ++b) {
    double* __restrict pb = P + b * lp;
    for (int i = b; i < d; ++i) {
      const double* __restrict w = Wt + i * lw;
      const double f = w[b];
      MSVIO_IVDEP
      for (int a = b; a <= i; ++a) pb[a] += f * w[a];
    }
    for (int a = b + 1; a < d; ++a) P[b + a * lp] = pb[a];
  }
  P_valid_ = true;
}

double LogdetObjective::gain(const TrailInformation& t, double p) const {
  if (!t.structured()) return gain(t.U, p, t.first_row);
  if (!(p > 0.0)) return 0.0;
  const int m = static_cast<int>(t.F.size());
  // gain = log det A + log det(Eᵀ A⁻¹ E) − log det(EᵀE), A = I + p F P Fᵀ (see the header), with
  // E = −[F_1; …; F_m] (the sign cancels in Eᵀ A⁻¹ E).
  LogProduct det_A;
  Eigen::Matrix3d G;
  const bool pose = t.block == 6;
  if (pose) {
    Ft_.resize(static_cast<size_t>(m));
    for (int a = 0; a < m; ++a) Ft_[static_cast<size_t>(a)] << t.F[static_cast<size_t>(a)], t.Fr[static_cast<size_t>(a)];
  }
  if (pose && diagonal_inv_.size() > 0) {
    // P = diag(D_k): A = blkdiag(I + p F̃_k D_k F̃_kᵀ), as in the isotropic case below.
    G.setZero();
    for (int a = 0; a < m; ++a) {
      const Eigen::Matrix<double, 2, 6>& Fk = Ft_[static_cast<size_t>(a)];
      const Eigen::Matrix<double, 6, 1> D = p * diagonal_inv_.segment<6>(t.rows[static_cast<size_t>(a)]);
      const Eigen::Matrix2d Ak = Eigen::Matrix2d::Identity() + Fk * D.asDiagonal() * Fk.transpose();
      const double det = Ak(0, 0) * Ak(1, 1) - Ak(0, 1) * Ak(1, 0);
      Eigen::Matrix2d Ak_inv;
      Ak_inv << Ak(1, 1), -Ak(0, 1), -Ak(1, 0), Ak(0, 0);
      const Eigen::Matrix<double, 2, 3>& Fp = t.F[static_cast<size_t>(a)];
      G.noalias() += Fp.transpose() * (Ak_inv / det) * Fp;
      det_A *= det;
    }
  } else if (!pose && isotropic_ > 0.0) {
    // P = c I: the blocks F_j P_jk F_kᵀ vanish for j ≠ k, A = blkdiag(I + p c F_k F_kᵀ).
    const double pc = p * isotropic_;
    G.setZero();
    for (const auto& Fk : t.F) {
      const Eigen::Matrix2d Ak = Eigen::Matrix2d::Identity() + pc * Fk * Fk.transpose();
      const double det = Ak(0, 0) * Ak(1, 1) - Ak(0, 1) * Ak(1, 0);
      Eigen::Matrix2d Ak_inv;
      Ak_inv << Ak(1, 1), -Ak(0, 1), -Ak(1, 0), Ak(0, 0);
      G.noalias() += Fk.transpose() * (Ak_inv / det) * Fk;
      det_A *= det;
    }
  } else {
    refreshCovariance();
    // One in-place LDLᵀ of the (q + 3) × (q + 3) lower triangle of [A, E; Eᵀ, 0] stopped after
    // q pivots: they give det A = Π d_j and the trailing 3 × 3 block is then 0 − Eᵀ A⁻¹ E. Hand-rolled: at these sizes (q ≤ 2n) Eigen's dynamic kernels cost more in
    // dispatch and packing than in arithmetic.
    const int q = 2 * m, N = q + 3;
    if (A_.rows() < N) A_.resize(N, N);
    if (R_.size() < 2 * P_.rows()) R_.resize(2 * P_.rows());
    bool ok;
    if (pose) {
      ok = generalGainKernel<6>(P_, Ft_.data(), t, p, A_.data(), A_.outerStride(), R_.data(), P_.rows(), &det_A, &G);
    } else {
      ok = generalGainKernel<3>(P_, t.F.data(), t, p, A_.data(), A_.outerStride(), R_.data(), P_.rows(), &det_A, &G);
    }
    if (!ok) return 0.0;
  }
  const double g = det_A.log() + logdet3(G) - t.logdet_EtE;
  return g > 0.0 ? g : 0.0;
}

void LogdetObjective::add(const TrailInformation& t, double p) {
  if (!t.structured()) return add(t.U, p, t.first_row);
  if (!(p > 0.0)) return;
  // M ← M + p Λ_l with Λ_jk = δ_jk J_j − J_j G⁻¹ J_k (J_k = F_kᵀF_k, G = Σ J_k; TrailInformation),
  // then a fresh Cholesky factor (6.8).
  const size_t m = t.F.size();
  std::vector<Eigen::Matrix3d>& J = J_;  // member workspaces: no allocation per pick
  J.resize(m);
  Eigen::Matrix3d G = Eigen::Matrix3d::Zero();
  for (size_t a = 0; a < m; ++a) G += (J[a] = t.F[a].transpose() * t.F[a]);
  const Eigen::Matrix3d G_inv = G.inverse();
  // Only the lower triangle of M is kept (the factorization reads no more): block (rows_a, rows_b)
  // lies in it for a ≤ b, the rows running latest first.
  if (t.block == 6) {
    // Pose states: Λ_ab = δ_ab F̃_aᵀF̃_a − K_a G⁻¹ K_bᵀ, K_a = F̃_aᵀ F_a (TrailInformation::lambda).
    std::vector<Eigen::Matrix<double, 2, 6>>& Ft = Ft_;  // also the downdate's F̃ below
    std::vector<Eigen::Matrix<double, 6, 3>>& K = K_;
    Ft.resize(m);
    K.resize(m);
    for (size_t a = 0; a < m; ++a) {
      Ft[a] << t.F[a], t.Fr[a];
      K[a] = Ft[a].transpose() * t.F[a];
    }
    for (size_t a = 0; a < m; ++a) {
      const Eigen::Matrix<double, 6, 3> KaG = p * K[a] * G_inv;
      for (size_t b = a; b < m; ++b) M_.block<6, 6>(t.rows[a], t.rows[b]).noalias() -= KaG * K[b].transpose();
      M_.block<6, 6>(t.rows[a], t.rows[a]).noalias() += p * Ft[a].transpose() * Ft[a];
    }
  } else {
    for (size_t a = 0; a < m; ++a) {
      const Eigen::Matrix3d JaG = p * J[a] * G_inv;
      for (size_t b = a; b < m; ++b) M_.block<3, 3>(t.rows[a], t.rows[b]).noalias() -= JaG * J[b];
      M_.block<3, 3>(t.rows[a], t.rows[a]) += p * J[a];
    }
  }
  isotropic_ = 0.0;
  if (dim() < kMinDowndateDim) {
    // Small state (the 5-keyframe position window, d = 15): refactoring M (d³/6) and forming P
    // again before the next gain (d³/3) costs less than the downdate's fixed overhead.
    diagonal_inv_.resize(0);
    L_ = M_;
    ok_ = choleskyLowerInPlace(L_) && ok_;
    L_valid_ = true;
    P_valid_ = false;
    return;
  }
  // P = M⁻¹ follows by a rank-(2m − 3) downdate (downdateCovariance), O(d² m) instead of the
  // d³/2 of a refactorization and inversion; L is refactored only when something asks for it.
  if (!P_valid_) {
    if (diagonal_inv_.size() > 0) {
      P_ = diagonal_inv_.asDiagonal();
      P_valid_ = true;
    } else {
      refreshCovariance();
    }
  }
  diagonal_inv_.resize(0);
  bool downdated;
  if (t.block == 6) {
    downdated = downdateCovariance<6>(t, Ft_.data(), p);  // Ft_: [F_k, Fr_k], formed above
  } else {
    downdated = downdateCovariance<3>(t, t.F.data(), p);
  }
  L_valid_ = false;
  if (!downdated) P_valid_ = false;  // (rounding garbage) P again from a fresh factor of M
}

template <int S>
bool LogdetObjective::downdateCovariance(const TrailInformation& t, const Eigen::Matrix<double, 2, S>* F,
                                         double p) {
  // Adding the trail is measuring z = F̃ x + E l (noise I/p) with the landmark l free (no prior).
  // The Kalman update with l's prior covariance → ∞ gives, with Y = P F̃ᵀ and A = I + p F̃ P F̃ᵀ
  // (the gain's A), P' = P − p Y Q Yᵀ, Q = A⁻¹ − A⁻¹E (EᵀA⁻¹E)⁻¹ EᵀA⁻¹ (= (M + p Λ_l)⁻¹ by the
  // Woodbury identity, Λ_l the Schur complement 6.21). With A = L_A L_Aᵀ, X = L_A⁻¹E = H [R; 0]
  // (Householder), Q = T Tᵀ where T = L_A⁻ᵀ H[:, 3:] (2m × (2m − 3)): one downdate
  // P ← P − Z Zᵀ, Z = √p Y T, of rank 2m − 3 (Λ_l's rank) touching the lower triangle, mirrored.
  const int m = static_cast<int>(t.F.size()), q = 2 * m, k = q - 3, d = dim();
  if (k <= 0) return true;  // m < 2: Λ_l = 0
  // Workspaces only grow (no allocation per pick once the largest trail was added); the kernels
  // index them with their leading dimensions.
  if (Y_.rows() != d || Y_.cols() < q) Y_.resize(d, q);
  if (T_.rows() < q || T_.cols() < q + 3) T_.resize(q, q + 3);  // columns: L_A (q), X (3)
  if (Z_.rows() != d || Z_.cols() < k) Z_.resize(d, k);
  double* __restrict P = P_.data();
  const Eigen::Index lp = P_.outerStride();
  double* __restrict Y = Y_.data();
  const Eigen::Index ly = Y_.outerStride();
  // Y = P F̃ᵀ: column 2a + c is Σ_s F̃_a(c, s) P(:, rows_a + s) (one pass per column).
  for (int a = 0; a < m; ++a) {
    const double* __restrict pa = P + t.rows[static_cast<size_t>(a)] * lp;
    for (int c = 0; c < 2; ++c) {
      double* __restrict y = Y + (2 * a + c) * ly;
      double f[S];
      for (int s = 0; s < S; ++s) f[s] = F[a](c, s);
      MSVIO_IVDEP
      for (int i = 0; i < d; ++i) {
        double v = 0.0;
        for (int s = 0; s < S; ++s) v += f[s] * pa[i + s * lp];
        y[i] = v;
      }
    }
  }
  // A = I + p F̃ Y (lower triangle), its Cholesky factor L_A in place.
  Eigen::MatrixXd& LA = T_;
  for (int b = 0; b < m; ++b) {
    for (int e = 0; e < 2; ++e) {
      const int j = 2 * b + e;
      const double* __restrict y = Y + j * ly;
      for (int a = b; a < m; ++a) {
        const int ra = t.rows[static_cast<size_t>(a)];
        for (int c = (a == b ? e : 0); c < 2; ++c) {
          double v = 0.0;
          for (int s = 0; s < S; ++s) v += F[a](c, s) * y[ra + s];
          LA(2 * a + c, j) = p * v + (2 * a + c == j ? 1.0 : 0.0);
        }
      }
    }
  }
  scratch_.resize(2 * static_cast<size_t>(q));
  double* inv = scratch_.data();  // 1 / L_A(j, j)
  double* hp = inv + q;           // a reflector's w over the k columns of T
  for (int j = 0; j < q; ++j) {
    double dj = LA(j, j);
    for (int r = 0; r < j; ++r) dj -= LA(j, r) * LA(j, r);
    if (!(dj > 0.0)) return false;  // cannot happen for A ⪰ I but for rounding garbage
    const double l = std::sqrt(dj);
    inv[j] = 1.0 / l;
    LA(j, j) = l;
    for (int i = j + 1; i < q; ++i) {
      double v = LA(i, j);
      for (int r = 0; r < j; ++r) v -= LA(i, r) * LA(j, r);
      LA(i, j) = v * inv[j];
    }
  }
  // X = L_A⁻¹ E (E = [F_1; …; F_m], the sign cancels), then its Householder QR in place.
  auto X = T_.middleCols(q, 3);
  for (int a = 0; a < m; ++a) X.middleRows<2>(2 * a) = t.F[static_cast<size_t>(a)];
  for (int c = 0; c < 3; ++c) {
    for (int i = 0; i < q; ++i) {
      double v = X(i, c);
      for (int r = 0; r < i; ++r) v -= LA(i, r) * X(r, c);
      X(i, c) = v * inv[i];
    }
  }
  double tau[3];
  for (int c = 0; c < 3; ++c) {  // X(c:, c) ← v_c (v_c(0) = x_0 − α), H_c = I − τ_c v_c v_cᵀ
    double nrm2 = 0.0;
    for (int i = c; i < q; ++i) nrm2 += X(i, c) * X(i, c);
    const double alpha = X(c, c) > 0.0 ? -std::sqrt(nrm2) : std::sqrt(nrm2);
    X(c, c) -= alpha;
    double vv = 0.0;
    for (int i = c; i < q; ++i) vv += X(i, c) * X(i, c);
    tau[c] = vv > 0.0 ? 2.0 / vv : 0.0;
    for (int c2 = c + 1; c2 < 3; ++c2) {
      double w = 0.0;
      for (int i = c; i < q; ++i) w += X(i, c) * X(i, c2);
      w *= tau[c];
      for (int i = c; i < q; ++i) X(i, c2) -= w * X(i, c);
    }
  }
  // T = L_A⁻ᵀ H[:, 3:] (q × k, row-major in Tr_: its rows are what the substitution combines):
  // H[:, 3:] = H_0 H_1 H_2 [0; I], each reflector applied to all k columns in one pass over the rows
  // i of T (the k entries of row i contiguous): w_r = τ_c Σ_i v_c(i) T(i, r) (per column the same
  // sum in the same order as one column at a time), T(i, r) −= w_r v_c(i); then L_Aᵀ T = H[:, 3:]
  // by back substitution on whole rows.
  // Column-major k × q = row-major q × k: row i of T is the first k entries of Tr_.col(i).
  if (Tr_.rows() < k || Tr_.cols() < q) Tr_.resize(k, q);
  double* __restrict Tr = Tr_.data();
  const Eigen::Index lt = Tr_.outerStride();
  for (int i = 0; i < q; ++i) {
    for (int r = 0; r < k; ++r) Tr[r + i * lt] = r + 3 == i ? 1.0 : 0.0;
  }
  for (int c = 2; c >= 0; --c) {
    for (int r = 0; r < k; ++r) hp[r] = 0.0;  // w
    for (int i = c; i < q; ++i) {
      const double v = X(i, c);
      const double* __restrict ti = Tr + i * lt;
      MSVIO_IVDEP
      for (int r = 0; r < k; ++r) hp[r] += v * ti[r];
    }
    for (int r = 0; r < k; ++r) hp[r] *= tau[c];
    for (int i = c; i < q; ++i) {
      const double v = X(i, c);
      double* __restrict ti = Tr + i * lt;
      MSVIO_IVDEP
      for (int r = 0; r < k; ++r) ti[r] -= hp[r] * v;
    }
  }
  for (int i = q - 1; i >= 0; --i) {
    double* __restrict ti = Tr + i * lt;
    for (int j = i + 1; j < q; ++j) {
      const double f = LA(j, i);
      const double* __restrict tj = Tr + j * lt;
      MSVIO_IVDEP
      for (int r = 0; r < k; ++r) ti[r] -= f * tj[r];
    }
    MSVIO_IVDEP
    for (int r = 0; r < k; ++r) ti[r] *= inv[i];
  }
  // Z = √p Y T, four columns of Y and two columns of Z per pass (each z(i) takes the same sums in
  // the same order as one column at a time).
  double* __restrict Z = Z_.data();
  const Eigen::Index lz = Z_.outerStride();
  const double sp = std::sqrt(p);
  int r = 0;
  for (; r + 1 < k; r += 2) {
    double* __restrict z = Z + r * lz;
    double* __restrict w = z + lz;
    for (int i = 0; i < d; ++i) z[i] = w[i] = 0.0;
    int c = 0;
    for (; c + 3 < q; c += 4) {
      const double t0 = sp * Tr[r + c * lt], t1 = sp * Tr[r + (c + 1) * lt];
      const double t2 = sp * Tr[r + (c + 2) * lt], t3 = sp * Tr[r + (c + 3) * lt];
      const double u0 = sp * Tr[r + 1 + c * lt], u1 = sp * Tr[r + 1 + (c + 1) * lt];
      const double u2 = sp * Tr[r + 1 + (c + 2) * lt], u3 = sp * Tr[r + 1 + (c + 3) * lt];
      const double* __restrict y0 = Y + c * ly;
      const double* __restrict y1 = y0 + ly;
      const double* __restrict y2 = y1 + ly;
      const double* __restrict y3 = y2 + ly;
      MSVIO_IVDEP
      for (int i = 0; i < d; ++i) {
        z[i] += (t0 * y0[i] + t1 * y1[i]) + (t2 * y2[i] + t3 * y3[i]);
        w[i] += (u0 * y0[i] + u1 * y1[i]) + (u2 * y2[i] + u3 * y3[i]);
      }
    }
    for (; c + 1 < q; c += 2) {  // q = 2m is even: no single column of Y is left
      const double t0 = sp * Tr[r + c * lt], t1 = sp * Tr[r + (c + 1) * lt];
      const double u0 = sp * Tr[r + 1 + c * lt], u1 = sp * Tr[r + 1 + (c + 1) * lt];
      const double* __restrict y0 = Y + c * ly;
      const double* __restrict y1 = y0 + ly;
      MSVIO_IVDEP
      for (int i = 0; i < d; ++i) {
        z[i] += t0 * y0[i] + t1 * y1[i];
        w[i] += u0 * y0[i] + u1 * y1[i];
      }
    }
  }
  for (; r < k; ++r) {  // k = 2m − 3 is odd: the last column of Z alone
    double* __restrict z = Z + r * lz;
    for (int i = 0; i < d; ++i) z[i] = 0.0;
    int c = 0;
    for (; c + 3 < q; c += 4) {
      const double t0 = sp * Tr[r + c * lt], t1 = sp * Tr[r + (c + 1) * lt];
      const double t2 = sp * Tr[r + (c + 2) * lt], t3 = sp * Tr[r + (c + 3) * lt];
      const double* __restrict y0 = Y + c * ly;
      const double* __restrict y1 = y0 + ly;
      const double* __restrict y2 = y1 + ly;
      const double* __restrict y3 = y2 + ly;
      MSVIO_IVDEP
      for (int i = 0; i < d; ++i) z[i] += (t0 * y0[i] + t1 * y1[i]) + (t2 * y2[i] + t3 * y3[i]);
    }
    for (; c + 1 < q; c += 2) {
      const double t0 = sp * Tr[r + c * lt], t1 = sp * Tr[r + (c + 1) * lt];
      const double* __restrict y0 = Y + c * ly;
      const double* __restrict y1 = y0 + ly;
      MSVIO_IVDEP
      for (int i = 0; i < d; ++i) z[i] += t0 * y0[i] + t1 * y1[i];
    }
  }
  // P ← P − Z Zᵀ on the lower triangle, four columns of Z per pass, then mirrored. k is odd: the
  // last pass takes the last four columns, then the remaining pair (k mod 4 = 3) and single column
  // in order, each entry rounded after each group as in one pass per group.
  const int full = k / 4 - 1;  // four-column passes before the last (−1 when k < 4)
  const bool pair = k % 4 == 3;
  for (int j = 0; j < d; ++j) {
    double* __restrict pj = P + j * lp;
    int g = 0;
    for (; g < full; ++g) {
      const double* __restrict z0 = Z + 4 * g * lz;
      const double* __restrict z1 = z0 + lz;
      const double* __restrict z2 = z1 + lz;
      const double* __restrict z3 = z2 + lz;
      const double c0 = z0[j], c1 = z1[j], c2 = z2[j], c3 = z3[j];
      MSVIO_IVDEP
      for (int i = j; i < d; ++i) pj[i] -= (c0 * z0[i] + c1 * z1[i]) + (c2 * z2[i] + c3 * z3[i]);
    }
    const double* __restrict v0 = Z + (k - 1) * lz;  // the single last column
    const double e0 = v0[j];
    const double* __restrict w0 = Z + (k - 3) * lz;  // the pair before it (when k mod 4 = 3)
    const double* __restrict w1 = w0 + lz;
    if (full >= 0) {
      const double* __restrict z0 = Z + 4 * full * lz;
      const double* __restrict z1 = z0 + lz;
      const double* __restrict z2 = z1 + lz;
      const double* __restrict z3 = z2 + lz;
      const double c0 = z0[j], c1 = z1[j], c2 = z2[j], c3 = z3[j];
      if (pair) {
        const double d0 = w0[j], d1 = w1[j];
        MSVIO_IVDEP
        for (int i = j; i < d; ++i) {
          double x = pj[i] - ((c0 * z0[i] + c1 * z1[i]) + (c2 * z2[i] + c3 * z3[i]));
          x -= d0 * w0[i] + d1 * w1[i];
          pj[i] = x - e0 * v0[i];
        }
      } else {
        MSVIO_IVDEP
        for (int i = j; i < d; ++i) pj[i] = (pj[i] - ((c0 * z0[i] + c1 * z1[i]) + (c2 * z2[i] + c3 * z3[i]))) - e0 * v0[i];
      }
    } else if (pair) {  // k = 3
      const double d0 = w0[j], d1 = w1[j];
      MSVIO_IVDEP
      for (int i = j; i < d; ++i) pj[i] = (pj[i] - (d0 * w0[i] + d1 * w1[i])) - e0 * v0[i];
    } else {  // k = 1
      MSVIO_IVDEP
      for (int i = j; i < d; ++i) pj[i] -= e0 * v0[i];
    }
  }
  for (int j = 0; j < d; ++j) {
    for (int i = j + 1; i < d; ++i) P[j + i * lp] = P[i + j * lp];
  }
  return true;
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
    return objective.gain(candidates[i], weights[i]);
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
      objective.add(candidates[best_i], weights[best_i]);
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
    objective.add(candidates[best_i], weights[best_i]);
    out.chosen.push_back(best_i);
    out.gains.push_back(best);
  }
  out.value = objective.value();
  return out;
}

}  // namespace msvio::selection
