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
  std::vector<int> keyframe_segments;       ///< parallel to keyframes: tracking segment index
  std::vector<TrackingSegment> segments;    ///< continuous stretches; gaps between them have no odometry
  Trajectory imu_rate;                      ///< IMU-rate propagated poses while tracking
  /// Status changes, failures, gaps ("t: what") and input problems ("input: what", including the
  /// reader's warnings about rows it dropped at open: missing images, out-of-order stamps).
  std::vector<std::string> events;
  std::vector<KeyframeTiming> timings;
  int images = 0;
  int imu_samples = 0;
  int input_errors = 0;                     ///< measurements the estimator rejected
  int resets = 0;
  EstimatorStatus final_status = EstimatorStatus::kInitializing;
  int dropped_keyframes = 0;                ///< real-time mode: keyframes the busy back-end skipped
  /// Longest addImu()/addImage() call [ms] (steady clock; reported, never used in a decision).
  double max_call_ms = 0.0;
  double median_image_call_ms = 0.0;        ///< median addImage() call [ms]
};

/// Feeds every measurement of `reader` (from its current position) to a new Estimator.
/// `progress` (optional) is called with the fraction done every ~1 %. With options.realtime the
/// measurements are played back at `realtime_speed` × their recorded rate (wall clock), as a
/// live sensor would deliver them, and the run ends with Estimator::flush().
Result<DatasetRunResult> runEstimatorOnDataset(DatasetReader& reader, const EstimatorOptions& options,
                                               const std::function<void(double)>& progress = nullptr,
                                               double realtime_speed = 1.0);

}  // namespace msvio
