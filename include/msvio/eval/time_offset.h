#pragma once
/// @file Time-offset estimation between an estimated trajectory and ground truth (thesis H.1):
/// the norms of the angular velocities of both trajectories (frame independent, observable by
/// both) are resampled on a common uniform grid, smoothed with the same Gaussian kernel, and
/// the offset minimizing their mean squared difference is found by a grid search over whole
/// samples followed by a golden-section refinement on the continuous offset.
///
/// Convention: t_gt = t_est + offset, i.e. the offset is added to the estimate's stamps.

#include <string>
#include <vector>

#include "msvio/core/params.h"
#include "msvio/core/pose.h"
#include "msvio/core/status.h"

namespace msvio::eval {

/// How the time offset is obtained and the estimator's parameters.
struct TimeOffsetOptions {
  std::string mode = "given";        ///< given | estimate
  double offset = 0.0;               ///< [s] the given offset (mode given), added to estimate stamps
  double search_range = 0.5;         ///< [s] offsets searched in [-range, +range] (mode estimate)
  double resample_rate = 200.0;      ///< [Hz] common grid rate of the angular-speed signals
  double smoothing_sigma = 0.02;     ///< [s] Gaussian smoothing sigma applied to both signals
  double derivative_interval = 0.04; ///< [s] speeds from pose pairs at least this far apart
  std::string signal = "angular_speed";  ///< angular_speed | linear_speed (position-only ground truth)

  template <class V>
  void visitFields(V& v) {
    v("mode", mode, "[-] use the given offset or estimate it (H.1)", Constraint::oneOf({"given", "estimate"}));
    v("offset", offset, "[s] given time offset added to the estimate's stamps (t_gt = t_est + offset)");
    v("search_range", search_range, "[s] half-width of the offset search interval", Constraint::positive());
    v("resample_rate", resample_rate, "[Hz] rate of the common resampling grid", Constraint::positive());
    v("smoothing_sigma", smoothing_sigma, "[s] Gaussian smoothing sigma (0 = none)", Constraint::nonNegative());
    v("derivative_interval", derivative_interval,
      "[s] differentiate over pose pairs at least this far apart (0: consecutive poses); a longer baseline "
      "keeps pose noise from inflating the speed norm",
      Constraint::nonNegative());
    v("signal", signal, "[-] signal compared: norm of angular velocity or of linear velocity",
      Constraint::oneOf({"angular_speed", "linear_speed"}));
  }
};

/// Outcome of the time-offset estimation.
struct TimeOffsetEstimate {
  double offset = 0.0;          ///< [s] t_gt = t_est + offset
  double cost = 0.0;            ///< mean squared signal difference at the optimum [(rad/s)^2 or (m/s)^2]
  double correlation = 0.0;     ///< Pearson correlation of the two signals at the optimum [-]
  std::size_t overlap_samples = 0;  ///< grid samples compared at the optimum
  std::string signal;           ///< the signal used
};

/// Speed signal of a trajectory: |Log(q_i^-1 q_j)| / dt (angular) or |p_j - p_i| / dt (linear)
/// with j the first pose at least `min_interval` [s] after i (j = i + 1 when 0), stamped at the
/// interval midpoints [s since the first pose].
void speedSignal(const Trajectory& traj, bool angular, std::vector<double>* t_s, std::vector<double>* value,
                 double min_interval = 0.0);

/// Estimates the offset (thesis H.1). Errors: too little data or too short an overlap for
/// every offset in the search range.
Result<TimeOffsetEstimate> estimateTimeOffset(const Trajectory& est, const Trajectory& gt,
                                              const TimeOffsetOptions& options);

}  // namespace msvio::eval
