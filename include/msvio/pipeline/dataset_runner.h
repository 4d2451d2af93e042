#pragma once
/// @file Runs the Estimator over a dataset in timestamp order on the calling thread (offline
/// mode: deterministic bit for bit). Used by `msvio run`, `msvio demo` and the system tests.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "msvio/core/pose.h"
#include "msvio/core/status.h"
#include "msvio/io/dataset.h"
#include "msvio/pipeline/estimator.h"

namespace msvio {

struct DatasetRunResult {
  Trajectory keyframes;                     ///< body poses after each optimization
  std::vector<Eigen::MatrixXd> covariances; ///< parallel to keyframes (15×15 or empty)
  std::vector<Eigen::Vector3d> velocities;  ///< parallel to keyframes [m/s]
  Trajectory imu_rate;                      ///< IMU-rate propagated poses while tracking
  std::vector<std::string> events;          ///< status changes, failures, input errors ("t: what")
  std::vector<KeyframeTiming> timings;
  int images = 0;
  int imu_samples = 0;
  int input_errors = 0;                     ///< measurements the estimator rejected
  int resets = 0;
  EstimatorStatus final_status = EstimatorStatus::kInitializing;
};

/// Feeds every measurement of `reader` (from its current position) to a new Estimator.
/// `progress` (optional) is called with the fraction done every ~1 %.
Result<DatasetRunResult> runEstimatorOnDataset(DatasetReader& reader, const EstimatorOptions& options,
                                               const std::function<void(double)>& progress = nullptr);

}  // namespace msvio
