// The simulated downward rangefinder (sim/range_sim.h).
#include "msvio/sim/range_sim.h"

#include <algorithm>
#include <cmath>

#include "msvio/sim/random.h"

namespace msvio::sim {

Eigen::Matrix3d rangefinderRotation() {
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d::UnitX();
  R.col(1) = -Eigen::Vector3d::UnitY();
  R.col(2) = -Eigen::Vector3d::UnitZ();
  return R;
}

std::vector<RangeSample> simulateRange(const Scene& scene, const SimTrajectory& traj, const RangeSpec& spec,
                                       Timestamp duration_ns, uint64_t seed, std::vector<RangeEvent>* events) {
  std::vector<RangeSample> out;
  if (events) events->clear();
  const Pose T_br(Eigen::Quaterniond(rangefinderRotation()), spec.p_br);
  Rng rng(mixSeed(seed ^ 0x4A46E0ULL));        // the noise (the stream of the first simulator)
  Rng faults(mixSeed(seed ^ 0x7D10F5A3ULL));   // drop-outs and outliers
  double next_dropout_s = spec.dropout_rate_hz > 0.0 ? -std::log(faults.uniform()) / spec.dropout_rate_hz : 1e300;
  double dropout_until_s = -1.0;
  for (int k = 0;; ++k) {
    const Timestamp t = static_cast<Timestamp>(std::llround(k * 1e9 / spec.rate_hz));
    if (t > duration_ns) break;
    const double ts = toSec(t);
    const Pose T_wr = traj.evaluate(ts).T_wb * T_br;
    const auto hit = scene.castRay(T_wr.p, T_wr.q * Eigen::Vector3d::UnitZ());
    const double n = rng.normal();
    double range = 0.0;  // no return
    RangeEvent ev = RangeEvent::kNoReturn;
    if (hit && hit->range <= spec.max_range) {
      range = std::max(0.0, hit->range + spec.noise_std * n);
      ev = RangeEvent::kNominal;
    }
    // Drop-out bursts: Poisson starts, each dropout_duration_s long.
    while (ts >= next_dropout_s) {
      dropout_until_s = std::max(dropout_until_s, next_dropout_s + spec.dropout_duration_s);
      next_dropout_s += -std::log(faults.uniform()) / spec.dropout_rate_hz;
    }
    if (ts < dropout_until_s) {
      range = 0.0;
      ev = RangeEvent::kDropout;
    } else if (spec.outlier_fraction > 0.0 && faults.uniform() < spec.outlier_fraction && range > spec.outlier_min_m) {
      range = faults.uniform(spec.outlier_min_m, range);
      ev = RangeEvent::kOutlier;
    }
    out.push_back({t, range});
    if (events) events->push_back(ev);
  }
  return out;
}

}  // namespace msvio::sim
