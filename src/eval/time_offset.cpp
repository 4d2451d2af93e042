#include "msvio/eval/time_offset.h"

#include <algorithm>
#include <cmath>

#include "msvio/core/so3.h"

namespace msvio::eval {
namespace {

/// A signal sampled on the lattice t = k0*dt + k*dt (seconds from a common origin).
struct GridSignal {
  long k0 = 0;
  std::vector<double> v;
};

/// Linear interpolation of (t, value) at the lattice points inside its span.
GridSignal resample(const std::vector<double>& t, const std::vector<double>& value, double dt) {
  GridSignal g;
  if (t.size() < 2) return g;
  const long k_begin = static_cast<long>(std::ceil(t.front() / dt));
  const long k_end = static_cast<long>(std::floor(t.back() / dt));
  if (k_end < k_begin) return g;
  g.k0 = k_begin;
  g.v.resize(static_cast<std::size_t>(k_end - k_begin + 1));
  std::size_t j = 0;
  for (long k = k_begin; k <= k_end; ++k) {
    const double tk = static_cast<double>(k) * dt;
    while (j + 2 < t.size() && t[j + 1] < tk) ++j;
    const double h = t[j + 1] - t[j];
    const double s = h > 0 ? std::clamp((tk - t[j]) / h, 0.0, 1.0) : 0.0;
    g.v[static_cast<std::size_t>(k - k_begin)] = (1.0 - s) * value[j] + s * value[j + 1];
  }
  return g;
}

/// Gaussian smoothing, kernel truncated at 3 sigma and renormalized at the ends.
void smooth(std::vector<double>* v, double sigma_samples) {
  if (sigma_samples <= 0.0 || v->size() < 3) return;
  const int r = std::max(1, static_cast<int>(std::ceil(3.0 * sigma_samples)));
  std::vector<double> w(static_cast<std::size_t>(2 * r + 1));
  for (int i = -r; i <= r; ++i) {
    w[static_cast<std::size_t>(i + r)] = std::exp(-0.5 * (i * i) / (sigma_samples * sigma_samples));
  }
  const std::vector<double> in = *v;
  const int n = static_cast<int>(in.size());
  for (int k = 0; k < n; ++k) {
    double sum = 0.0;
    double wsum = 0.0;
    for (int i = std::max(-r, -k); i <= std::min(r, n - 1 - k); ++i) {
      sum += w[static_cast<std::size_t>(i + r)] * in[static_cast<std::size_t>(k + i)];
      wsum += w[static_cast<std::size_t>(i + r)];
    }
    (*v)[static_cast<std::size_t>(k)] = sum / wsum;
  }
}

/// The smoothed ground-truth signal evaluated at continuous lattice coordinate x (in samples).
double sampleAt(const GridSignal& g, double x) {
  const double u = x - static_cast<double>(g.k0);
  const auto i = static_cast<long>(std::floor(u));
  const long n = static_cast<long>(g.v.size());
  if (i < 0) return g.v.front();
  if (i >= n - 1) return g.v.back();
  const double s = u - static_cast<double>(i);
  return (1.0 - s) * g.v[static_cast<std::size_t>(i)] + s * g.v[static_cast<std::size_t>(i + 1)];
}

}  // namespace

void speedSignal(const Trajectory& traj, bool angular, std::vector<double>* t_s, std::vector<double>* value,
                 double min_interval) {
  t_s->clear();
  value->clear();
  if (traj.empty()) return;
  const Timestamp origin = traj.front().t_ns;
  const Timestamp min_ns = std::max<Timestamp>(1, fromSec(min_interval));
  std::size_t j = 0;
  for (std::size_t i = 0; i + 1 < traj.size(); ++i) {
    j = std::max(j, i + 1);
    while (j < traj.size() && traj[j].t_ns - traj[i].t_ns < min_ns) ++j;
    if (j >= traj.size()) break;
    const double dt = toSec(traj[j].t_ns - traj[i].t_ns);
    const double d = angular ? logQuat(Eigen::Quaterniond(traj[i].pose.q.conjugate() * traj[j].pose.q)).norm()
                             : (traj[j].pose.p - traj[i].pose.p).norm();
    t_s->push_back(toSec(traj[i].t_ns - origin) + 0.5 * dt);
    value->push_back(d / dt);
  }
}

Result<TimeOffsetEstimate> estimateTimeOffset(const Trajectory& est, const Trajectory& gt,
                                              const TimeOffsetOptions& options) {
  if (Status s = validateOptions(options); !s.ok()) return s;
  if (est.size() < 10 || gt.size() < 10) {
    return Status::Errorf("time offset: need at least 10 poses in each trajectory (estimate {}, ground truth {})",
                          est.size(), gt.size());
  }
  const bool angular = options.signal == "angular_speed";
  std::vector<double> te, ve, tg, vg;
  speedSignal(est, angular, &te, &ve, options.derivative_interval);
  speedSignal(gt, angular, &tg, &vg, options.derivative_interval);
  // Common origin: the ground truth's first stamp; estimate times are relative to it too.
  const double shift_e = toSec(est.front().t_ns - gt.front().t_ns);
  for (double& t : te) t += shift_e;
  const double dt = 1.0 / options.resample_rate;
  GridSignal e = resample(te, ve, dt);
  GridSignal g = resample(tg, vg, dt);
  if (e.v.size() < 10 || g.v.size() < 10) return Status::Error("time offset: signals too short after resampling");
  smooth(&e.v, options.smoothing_sigma / dt);
  smooth(&g.v, options.smoothing_sigma / dt);

  // Coarse search over whole-sample shifts m: compare e[k] with g at lattice index k + m.
  const long m_max = static_cast<long>(std::ceil(options.search_range / dt));
  const std::size_t min_overlap = std::max<std::size_t>(10, std::min(e.v.size(), g.v.size()) / 2);
  const long ne = static_cast<long>(e.v.size());
  const long ng = static_cast<long>(g.v.size());
  double best_cost = std::numeric_limits<double>::infinity();
  long best_m = 0;
  for (long m = -m_max; m <= m_max; ++m) {
    // Lattice index of e[i] is e.k0 + i; of g[j] is g.k0 + j. Pair j = i + e.k0 + m - g.k0.
    const long off = e.k0 + m - g.k0;
    const long i0 = std::max(0L, -off);
    const long i1 = std::min(ne, ng - off);
    if (i1 - i0 < static_cast<long>(min_overlap)) continue;
    double sum = 0.0;
    for (long i = i0; i < i1; ++i) {
      const double d = e.v[static_cast<std::size_t>(i)] - g.v[static_cast<std::size_t>(i + off)];
      sum += d * d;
    }
    const double cost = sum / static_cast<double>(i1 - i0);
    if (cost < best_cost) {
      best_cost = cost;
      best_m = m;
    }
  }
  if (!std::isfinite(best_cost)) {
    return Status::Errorf("time offset: the trajectories overlap by less than {} samples for every offset in "
                          "+-{} s",
                          min_overlap, options.search_range);
  }

  // Golden-section refinement on the continuous shift x in [m-1, m+1] samples; the compared
  // set of estimate samples is held fixed so that the cost is continuous in x.
  const long off_lo = e.k0 + best_m - 1 - g.k0;
  const long off_hi = e.k0 + best_m + 1 - g.k0;
  const long i0 = std::max(0L, -off_lo);
  const long i1 = std::min(ne, ng - 1 - off_hi);
  auto cost_at = [&](double x, double* corr) {
    double sum = 0.0;
    double se = 0, sg = 0, see = 0, sgg = 0, seg = 0;
    for (long i = i0; i < i1; ++i) {
      const double ev = e.v[static_cast<std::size_t>(i)];
      const double gv = sampleAt(g, static_cast<double>(e.k0 + i) + x);
      sum += (ev - gv) * (ev - gv);
      se += ev;
      sg += gv;
      see += ev * ev;
      sgg += gv * gv;
      seg += ev * gv;
    }
    const double n = static_cast<double>(std::max(1L, i1 - i0));
    if (corr != nullptr) {
      const double cov = seg / n - (se / n) * (sg / n);
      const double var_e = see / n - (se / n) * (se / n);
      const double var_g = sgg / n - (sg / n) * (sg / n);
      *corr = (var_e > 0 && var_g > 0) ? cov / std::sqrt(var_e * var_g) : 0.0;
    }
    return sum / n;
  };
  double a = static_cast<double>(best_m) - 1.0;
  double b = static_cast<double>(best_m) + 1.0;
  const double phi = 0.5 * (std::sqrt(5.0) - 1.0);
  double x1 = b - phi * (b - a);
  double x2 = a + phi * (b - a);
  double f1 = cost_at(x1, nullptr);
  double f2 = cost_at(x2, nullptr);
  for (int it = 0; it < 60 && b - a > 1e-6; ++it) {
    if (f1 < f2) {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - phi * (b - a);
      f1 = cost_at(x1, nullptr);
    } else {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + phi * (b - a);
      f2 = cost_at(x2, nullptr);
    }
  }
  const double x = 0.5 * (a + b);
  TimeOffsetEstimate r;
  r.cost = cost_at(x, &r.correlation);
  r.offset = x * dt;
  r.overlap_samples = static_cast<std::size_t>(std::max(0L, i1 - i0));
  r.signal = options.signal;
  return r;
}

}  // namespace msvio::eval
