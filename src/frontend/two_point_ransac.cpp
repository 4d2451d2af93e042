// Gyro-aided 2-point RANSAC (thesis 3.1.3, eq. 3.1-3.5); see two_point_ransac.h for the math.

#include "msvio/frontend/two_point_ransac.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include <Eigen/Eigenvalues>

#include "msvio/core/so3.h"

namespace msvio {
namespace {

constexpr double kSqrtHalf = 0.70710678118654752440;
const double kZeroModelScale = std::sqrt(13.816 / 10.828);

/// Per-correspondence quantities shared by every hypothesis.
struct Pair {
  Eigen::Vector3d u;  ///< unit bearing in frame k
  Eigen::Vector3d r;  ///< unit bearing of frame k+1, rotated into frame k (R_kk1 u_{k+1})
  Eigen::Vector3d n;  ///< epipolar-plane normal u × r (eq. 3.3 / 3.4), |n| = sin(parallax)
  double parallax = 0.0;
};

/// Sampson error of one pair for direction t (eq. in the header comment).
double sampson(const Pair& p, const Eigen::Vector3d& t) {
  const double num = std::abs(t.dot(p.n));
  const double den2 = t.cross(p.u).squaredNorm() + t.cross(p.r).squaredNorm();
  if (!(den2 > 1e-24)) return num > 0.0 ? 1e9 : 0.0;
  return num / std::sqrt(den2);
}

/// +1: in front of both cameras for t, -1: in front of both for -t, 0: neither (a point
/// behind one camera whichever the sign). From λ_k u - λ_{k+1} r = t in least squares.
int depthSign(const Pair& p, const Eigen::Vector3d& t) {
  const double c = p.u.dot(p.r);
  const double ut = p.u.dot(t);
  const double rt = p.r.dot(t);
  const double lk = ut - c * rt;   // λ_k (1 - c²)
  const double lk1 = c * ut - rt;  // λ_{k+1} (1 - c²)
  if (lk > 0.0 && lk1 > 0.0) return 1;
  if (lk < 0.0 && lk1 < 0.0) return -1;
  return 0;
}

/// MSAC score: Σ min(e², th²) over all correspondences (lower is better; an outlier costs th²).
/// More accurate than counting inliers, and it lets the least-squares refinement be judged by
/// the same measure.
struct Score {
  int inliers = 0;
  double cost = std::numeric_limits<double>::infinity();
  bool better(const Score& o) const { return cost < o.cost; }
};

/// Classifies every pair for direction t; fixes the sign of t by cheirality (majority of the
/// high-parallax inliers) and writes the inlier flags when `flags` is given.
Score classify(const std::vector<Pair>& pairs, Eigen::Vector3d* t, const TwoPointRansacOptions& o,
               std::vector<uint8_t>* flags) {
  int votes = 0;
  for (const Pair& p : pairs) {
    if (p.parallax > o.cheirality_min_parallax_rad && sampson(p, *t) <= o.threshold_rad) votes += depthSign(p, *t);
  }
  if (votes < 0) *t = -*t;
  Score s;
  s.cost = 0.0;
  const double th2 = o.threshold_rad * o.threshold_rad;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const Pair& p = pairs[i];
    const double e = sampson(p, *t);
    bool in = e <= o.threshold_rad;
    if (in && p.parallax > o.cheirality_min_parallax_rad) in = depthSign(p, *t) > 0;
    if (in) {
      ++s.inliers;
      s.cost += e * e;
    } else {
      s.cost += th2;
    }
    if (flags) (*flags)[i] = in ? 1 : 0;
  }
  return s;
}

/// The zero-translation model (pure rotation): the error is the parallax split between the two
/// images, |n| / √2. It is a 2-dof residual where the epipolar one has 1 dof, so its threshold is
/// scaled by sqrt(χ²₂(0.999) / χ²₁(0.999)) = sqrt(13.82 / 10.83) to reject noise equally rarely.
Score classifyZero(const std::vector<Pair>& pairs, const TwoPointRansacOptions& o, std::vector<uint8_t>* flags) {
  Score s;
  s.cost = 0.0;
  const double th = o.threshold_rad * kZeroModelScale;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const double e = pairs[i].parallax * kSqrtHalf;
    const bool in = e <= th;
    // Scored on the epipolar scale so the two model kinds compare fairly.
    const double e_s = e / kZeroModelScale;
    if (in) {
      ++s.inliers;
      s.cost += e_s * e_s;
    } else {
      s.cost += o.threshold_rad * o.threshold_rad;
    }
    if (flags) (*flags)[i] = in ? 1 : 0;
  }
  return s;
}

/// Weighted least squares on the inliers: t̂ minimizes Σ (t·n_i)² / den_i², the smallest
/// eigenvector of Σ n_i n_iᵀ / den_i².
Eigen::Vector3d refineDirection(const std::vector<Pair>& pairs, const std::vector<uint8_t>& flags,
                                const Eigen::Vector3d& t) {
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < pairs.size(); ++i) {
    if (!flags[i]) continue;
    const Pair& p = pairs[i];
    const double den2 = t.cross(p.u).squaredNorm() + t.cross(p.r).squaredNorm();
    if (!(den2 > 1e-12)) continue;
    M.noalias() += p.n * p.n.transpose() / den2;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(M);
  Eigen::Vector3d t_new = es.eigenvectors().col(0);
  if (t_new.dot(t) < 0.0) t_new = -t_new;
  return t_new;
}

}  // namespace

double twoPointSampsonError(const Eigen::Vector3d& u_k, const Eigen::Vector3d& u_k1, const Eigen::Matrix3d& R_kk1,
                            const Eigen::Vector3d& t) {
  Pair p;
  p.u = u_k.normalized();
  p.r = (R_kk1 * u_k1).normalized();
  p.n = p.u.cross(p.r);
  return sampson(p, t.normalized());
}

Result<TwoPointRansacResult> twoPointRansac(const std::vector<Eigen::Vector2d>& xn_k,
                                            const std::vector<Eigen::Vector2d>& xn_k1, const Eigen::Matrix3d& R_kk1,
                                            const TwoPointRansacOptions& options) {
  if (xn_k.size() != xn_k1.size()) {
    return Status::Errorf("twoPointRansac: {} points in frame k but {} in frame k+1", xn_k.size(), xn_k1.size());
  }
  if (!R_kk1.allFinite()) return Status::Error("twoPointRansac: rotation R_kk1 is not finite");
  const size_t n = xn_k.size();
  TwoPointRansacResult out;
  out.inlier.assign(n, 1);
  out.num_inliers = static_cast<int>(n);
  if (n < 2) return out;

  std::vector<Pair> pairs(n);
  std::vector<double> parallax(n);
  std::vector<size_t> informative;  // pairs whose parallax is above the noise: the only useful samples
  informative.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    if (!xn_k[i].allFinite() || !xn_k1[i].allFinite()) {
      return Status::Errorf("twoPointRansac: correspondence {} is not finite", i);
    }
    Pair& p = pairs[i];
    p.u = Eigen::Vector3d(xn_k[i].x(), xn_k[i].y(), 1.0).normalized();
    p.r = (R_kk1 * Eigen::Vector3d(xn_k1[i].x(), xn_k1[i].y(), 1.0)).normalized();
    p.n = p.u.cross(p.r);
    p.parallax = p.n.norm();
    parallax[i] = p.parallax;
    if (p.parallax > 2.0 * options.threshold_rad) informative.push_back(i);
  }
  std::nth_element(parallax.begin(), parallax.begin() + n / 2, parallax.end());
  out.median_parallax_rad = parallax[n / 2];

  // The pure-rotation model competes with every translation hypothesis and wins ties (simpler).
  // Static scenes have no informative pair at all and end up here.
  Score best = classifyZero(pairs, options, nullptr);
  Eigen::Vector3d best_t = Eigen::Vector3d::Zero();
  bool have_t = false;

  std::mt19937 rng(options.seed);
  const size_t m = informative.size();
  int needed = options.max_iterations;
  int it = 0;
  for (; m >= 2 && it < std::min(needed, options.max_iterations); ++it) {
    // Plain modulo keeps the draw sequence identical across standard libraries.
    const size_t ia = rng() % m;
    size_t ib = rng() % (m - 1);
    if (ib >= ia) ++ib;
    const Pair& a = pairs[informative[ia]];
    const Pair& b = pairs[informative[ib]];
    Eigen::Vector3d t = a.n.cross(b.n);  // eq. 3.5
    const double norm = t.norm();
    // Nearly parallel epipolar planes: the intersection is ill-conditioned.
    if (!(norm > 1e-3 * a.parallax * b.parallax)) continue;
    t /= norm;
    const Score s = classify(pairs, &t, options, nullptr);
    if (s.better(best)) {
      best = s;
      best_t = t;
      have_t = true;
      const double w = static_cast<double>(s.inliers) / static_cast<double>(n);
      const double p_fail = 1.0 - w * w;
      if (p_fail <= 1e-12) {
        needed = it + 1;
      } else {
        const double k = std::log(1.0 - options.confidence) / std::log(p_fail);
        needed = static_cast<int>(std::min<double>(std::ceil(k), options.max_iterations));
      }
    }
  }
  out.iterations = it;

  if (!have_t) {
    out.translation_observable = false;
    out.num_inliers = classifyZero(pairs, options, &out.inlier).inliers;
    return out;
  }
  out.translation_observable = true;
  out.num_inliers = classify(pairs, &best_t, options, &out.inlier).inliers;
  if (options.refine) {
    // Iteratively reweighted least squares on the inliers, kept while the MSAC cost drops.
    std::vector<uint8_t> flags(n);
    for (int r = 0; r < 5; ++r) {
      Eigen::Vector3d t_new = refineDirection(pairs, out.inlier, best_t);
      const Score s = classify(pairs, &t_new, options, &flags);
      if (!s.better(best)) break;
      best = s;
      best_t = t_new;
      out.inlier.swap(flags);
      out.num_inliers = s.inliers;
    }
  }
  out.t_dir = best_t;
  return out;
}

Result<Eigen::Quaterniond> integrateGyro(const std::vector<ImuSample>& samples, Timestamp t0_ns, Timestamp t1_ns,
                                         const Eigen::Vector3d& gyro_bias, const GyroIntegration& how) {
  if (t1_ns < t0_ns) return Status::Errorf("integrateGyro: t1 {} ns is before t0 {} ns", t1_ns, t0_ns);
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  if (t1_ns == t0_ns) return q;
  if (samples.empty() || samples.front().t_ns > t0_ns || samples.back().t_ns < t1_ns) {
    return Status::Errorf("integrateGyro: the {} IMU samples do not cover [{}, {}] ns", samples.size(), t0_ns, t1_ns);
  }
  // First sample strictly after t0: it closes the sub-interval that starts at t0.
  auto it = std::upper_bound(samples.begin(), samples.end(), t0_ns,
                             [](Timestamp t, const ImuSample& s) { return t < s.t_ns; });
  // The raw rate at time t on the sample interval (prev, *it], linearly interpolated (midpoint).
  auto rate_at = [](const ImuSample& a, const ImuSample& b, Timestamp t) -> Eigen::Vector3d {
    if (b.t_ns <= a.t_ns) return b.gyro;
    const double s = static_cast<double>(t - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
    return a.gyro + s * (b.gyro - a.gyro);
  };
  Timestamp t_prev = t0_ns;
  for (; it != samples.end() && t_prev < t1_ns; ++it) {
    const Timestamp t_end = std::min(it->t_ns, t1_ns);
    const double dt = toSec(t_end - t_prev);
    Eigen::Vector3d raw = it->gyro;
    if (how.midpoint && it != samples.begin()) {
      const ImuSample& before = *(it - 1);
      raw = 0.5 * (rate_at(before, *it, t_prev) + rate_at(before, *it, t_end));
    }
    const Eigen::Vector3d half = 0.5 * dt * (how.L_w * (raw - gyro_bias));
    q = q * Eigen::Quaterniond(1.0, half.x(), half.y(), half.z());  // eq. 3.2, one factor
    q.normalize();
    t_prev = t_end;
  }
  return q;
}

std::optional<Eigen::Quaterniond> integrateGyroHeld(const std::vector<ImuSample>& samples, Timestamp t0_ns,
                                                    Timestamp t1_ns, const Eigen::Vector3d& gyro_bias,
                                                    const GyroIntegration& how) {
  if (t1_ns < t0_ns || samples.empty() || samples.front().t_ns > t0_ns) return std::nullopt;
  const Timestamp newest = samples.back().t_ns;
  if (t1_ns - newest > how.max_hold_ns) return std::nullopt;
  const Timestamp t_end = std::clamp(newest, t0_ns, t1_ns);  // integrated up to here, held after
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  if (t_end > t0_ns) {
    const Result<Eigen::Quaterniond> r = integrateGyro(samples, t0_ns, t_end, gyro_bias, how);
    if (!r.ok()) return std::nullopt;
    q = *r;
  }
  if (t_end < t1_ns) {
    q = (q * expQuat(Eigen::Vector3d(how.L_w * (samples.back().gyro - gyro_bias) * toSec(t1_ns - t_end)))).normalized();
  }
  return q;
}

}  // namespace msvio
