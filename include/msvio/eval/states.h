#pragma once
/// @file Velocity and IMU-bias estimates (msvio run's states.csv) against a ground truth that
/// has them (EuRoC state_groundtruth_estimate0): per-axis errors, RMS and NEES with the
/// estimate's own σ (issue 12, "full-state output").

#include <vector>

#include <Eigen/Core>

#include "msvio/core/status.h"
#include "msvio/eval/alignment.h"
#include "msvio/io/trajectory_io.h"

namespace msvio::eval {

/// One block (b_a, b_ω or speed) of the comparison, per matched state.
struct StateBlock {
  std::vector<Eigen::Vector3d> estimate, truth, sigma;  ///< per state (speed: x only)
  Eigen::Vector3d rmse = Eigen::Vector3d::Zero();       ///< per axis
  /// Mean of Σ_axes (e/σ)² over states with a σ: the NEES with the covariance's diagonal
  /// (cross-axis terms are not in states.csv). ≈ the number of axes when consistent.
  double nees_diagonal = 0.0;
  int nees_count = 0;
};

struct StateComparison {
  std::vector<double> t;  ///< [s] since the first matched state
  StateBlock acc_bias;    ///< [m/s^2]
  StateBlock gyro_bias;   ///< [rad/s]
  /// |v| [m/s] (frame-free: no alignment needed); σ of the speed from the velocity σ along v.
  StateBlock speed;
  /// v [m/s] in the estimate's world frame, the truth brought there by the trajectory's alignment
  /// (v_est ≈ (1/s) Rᵀ v_gt); empty without an alignment. NEES with the per-axis σ of states.csv.
  StateBlock velocity;
  /// False when every bias of the ground truth is exactly zero (a trajectory without bias
  /// estimates written in the EuRoC layout, e.g. the hybrid renders): the bias blocks stay empty.
  bool has_biases = true;
};

/// Matches each state to the ground truth at t_est + time_offset_s (linear interpolation; states
/// outside the ground truth or inside a gap longer than max_gap_s are left out). `alignment` (the
/// trajectory's, x_gt = s R x_est + t) enables the velocity block. Errors: no biases or velocities
/// in the ground truth, no state matched.
Result<StateComparison> compareStates(const std::vector<io::StampedState>& states, const io::GroundTruth& gt,
                                      double time_offset_s, double max_gap_s = 0.25,
                                      const Alignment* alignment = nullptr);

}  // namespace msvio::eval
