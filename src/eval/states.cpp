#include "msvio/eval/states.h"

#include <algorithm>
#include <cmath>

#include "diagonal_errors.h"

namespace msvio::eval {
namespace {

void finish(StateBlock& b, int axes) {
  std::vector<Eigen::Vector3d> errors(b.estimate.size());
  double nees = 0.0;
  for (std::size_t i = 0; i < b.estimate.size(); ++i) {
    errors[i] = b.estimate[i] - b.truth[i];
    const double e = diagonalNees(errors[i], b.sigma[i], axes);
    if (!std::isfinite(e)) continue;
    nees += e;
    ++b.nees_count;
  }
  b.rmse = rmsePerAxis(errors);
  b.nees_diagonal = b.nees_count > 0 ? nees / b.nees_count : 0.0;
}

}  // namespace

Result<StateComparison> compareStates(const std::vector<io::StampedState>& states, const io::GroundTruth& gt,
                                      double time_offset_s, double max_gap_s, const Alignment* alignment) {
  if (gt.acc_bias.size() != gt.poses.size() || gt.gyro_bias.size() != gt.poses.size() ||
      gt.velocity.size() != gt.poses.size() || gt.poses.size() < 2) {
    return Status::Errorf("states: the ground truth ({}) has no velocities and biases (EuRoC "
                          "state_groundtruth_estimate0 has them)",
                          gt.format);
  }
  StateComparison out;
  const auto nonzero = [](const std::vector<Eigen::Vector3d>& x) {
    return std::any_of(x.begin(), x.end(), [](const Eigen::Vector3d& b) { return !b.isZero(0.0); });
  };
  out.has_biases = nonzero(gt.acc_bias) || nonzero(gt.gyro_bias);
  const Timestamp offset = fromSec(time_offset_s), max_gap = fromSec(max_gap_s);
  std::size_t j = 0;
  Timestamp t_first = 0;
  for (const io::StampedState& s : states) {
    const Timestamp t = s.t_ns + offset;
    if (t < gt.poses.front().t_ns || t > gt.poses.back().t_ns) continue;
    while (j + 1 < gt.poses.size() && gt.poses[j + 1].t_ns < t) ++j;
    const std::size_t k = std::min(j + 1, gt.poses.size() - 1);
    const Timestamp dt = gt.poses[k].t_ns - gt.poses[j].t_ns;
    if (dt > max_gap) continue;
    const double f = dt > 0 ? static_cast<double>(t - gt.poses[j].t_ns) / static_cast<double>(dt) : 0.0;
    const auto lerp = [&](const std::vector<Eigen::Vector3d>& x) { return ((1 - f) * x[j] + f * x[k]).eval(); };
    if (out.t.empty()) t_first = s.t_ns;
    out.t.push_back(toSec(s.t_ns - t_first));
    if (out.has_biases) {
      out.acc_bias.estimate.push_back(s.b_a);
      out.acc_bias.truth.push_back(lerp(gt.acc_bias));
      out.acc_bias.sigma.push_back(s.sigma.segment<3>(12));
      out.gyro_bias.estimate.push_back(s.b_w);
      out.gyro_bias.truth.push_back(lerp(gt.gyro_bias));
      out.gyro_bias.sigma.push_back(s.sigma.segment<3>(9));
    }
    if (alignment != nullptr) {
      // The truth into the estimate's frame, where states.csv's per-axis σ holds.
      out.velocity.estimate.push_back(s.v);
      out.velocity.truth.push_back(alignment->R.transpose() * lerp(gt.velocity) / alignment->scale);
      out.velocity.sigma.push_back(s.sigma.segment<3>(6));
    }
    const double speed = s.v.norm();
    // σ of |v| to first order: the velocity σ along the direction of v (diagonal covariance).
    const double sigma_speed =
        speed > 1e-9 ? s.v.cwiseQuotient(Eigen::Vector3d::Constant(speed)).cwiseProduct(s.sigma.segment<3>(6)).norm()
                     : s.sigma.segment<3>(6).maxCoeff();
    out.speed.estimate.push_back(Eigen::Vector3d(speed, 0, 0));
    out.speed.truth.push_back(Eigen::Vector3d(lerp(gt.velocity).norm(), 0, 0));
    out.speed.sigma.push_back(Eigen::Vector3d(sigma_speed, 0, 0));
  }
  if (out.t.empty()) return Status::Error("states: no state stamp lies inside the ground truth");
  finish(out.acc_bias, 3);
  finish(out.gyro_bias, 3);
  finish(out.speed, 1);
  finish(out.velocity, 3);
  return out;
}

}  // namespace msvio::eval
