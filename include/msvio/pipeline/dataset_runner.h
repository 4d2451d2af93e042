#pragma once
/// @file Runs the Estimator over a dataset in timestamp order (offline mode: deterministic bit
/// for bit, sequential or pipelined). Used by `msvio run`, `msvio demo` and the system tests.

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "msvio/core/pose.h"
#include "msvio/core/status.h"
#include "msvio/io/dataset.h"
#include "msvio/pipeline/estimator.h"
#include "msvio/pipeline/timing_stats.h"

namespace msvio {

/// Where a run's per-keyframe and IMU-rate outputs go. An unset member: they are kept in
/// DatasetRunResult. A set one: each output is handed to it as it is produced and not kept, so
/// memory stays flat however long the run (`msvio run` streams them into its files). Called on
/// the thread that produces the output (pipelined: the back-end thread for keyframes), one
/// thread per member, in data order.
struct DatasetRunSinks {
  /// After each optimization; DatasetRunResult::keyframes, covariances, velocities and
  /// keyframe_segments stay empty.
  std::function<void(const OdometryOutput&)> keyframe;
  /// Every IMU-rate state while tracking; DatasetRunResult::imu_rate stays empty.
  std::function<void(const OdometryOutput&)> imu_rate;
  /// Each keyframe's timing as it finishes (from the keyframe thread); DatasetRunResult::timings
  /// stays empty (timing_stats has their medians either way).
  std::function<void(const KeyframeTiming&)> timing;
};

struct DatasetRunResult {
  size_t keyframes_published = 0;           ///< keyframe outputs (kept below or given to a sink)
  size_t imu_rate_published = 0;            ///< IMU-rate outputs (kept below or given to a sink)
  Trajectory keyframes;                     ///< body poses after each optimization
  /// Parallel to keyframes: the [δp, δθ] block (6×6) of the newest keyframe's covariance
  /// (OdometryOutput::covariance), or empty.
  std::vector<Eigen::MatrixXd> covariances;
  std::vector<Eigen::Vector3d> velocities;  ///< parallel to keyframes [m/s]
  std::vector<int> keyframe_segments;       ///< parallel to keyframes: tracking segment index
  std::vector<TrackingSegment> segments;    ///< continuous stretches; gaps between them have no odometry
  Trajectory imu_rate;                      ///< IMU-rate propagated poses while tracking
  /// Status changes, failures, gaps ("t: what") and input problems ("input: what", including the
  /// reader's warnings about rows it dropped at open: missing images, out-of-order stamps).
  std::vector<std::string> events;
  /// The IMU noise the estimator used and where each value came from (ImuOptions::describeNoise).
  std::string imu_noise;
  /// Each camera's calibration at the end of the run, body frame (Estimator::calibration()).
  std::vector<CameraCalibrationEstimate> calibration;
  Eigen::Vector3d acc_scale = Eigen::Vector3d::Zero();  ///< Estimator::accScale() at the end
  ImuIntrinsicsEstimate imu_intrinsics;                 ///< Estimator::imuIntrinsics() at the end
  std::vector<KeyframeTiming> timings;      ///< per keyframe, unless given to DatasetRunSinks::timing
  KeyframeTimingStats timing_stats;         ///< medians over every keyframe's timing (bounded memory)
  int images = 0;
  int imu_samples = 0;
  int range_samples = 0;          ///< rangefinder readings in the dataset
  int range_samples_ignored = 0;  ///< of them, not used (no auxiliary estimator: estimator.aux.mode)
  int depth_frames = 0;           ///< depth frames in the dataset's stream
  int depth_frames_used = 0;      ///< of them, given to their camera's image (the depth-aided velocity, 7.5)
  int depth_frames_ignored = 0;   ///< the others (an `input:` event says why)
  int depth_images_without_depth = 0;  ///< images of the depth camera that had no depth frame
  DepthLookupStats depth_lookup;       ///< the features' depth lookups (frontend/depth_lookup.h)
  std::optional<AuxStats> aux_stats;   ///< what the auxiliary estimator used and rejected (when it ran)
  /// The auxiliary estimator and the odometry state machine ran (docs/aux.md): imu_rate (and the
  /// IMU-rate sink) then holds the final stream.
  bool aux = false;
  SourceSwitchStats switch_stats;  ///< its source switches (aux only)
  int input_errors = 0;                     ///< measurements the estimator rejected
  int resets = 0;
  EstimatorStatus final_status = EstimatorStatus::kInitializing;
  int dropped_keyframes = 0;                ///< real-time mode: keyframes the busy back-end skipped
  int pseudo_keyframes_not_derotated = 0;   ///< multicamera.derotate on, but no IMU across the bracket
  /// Longest addImu()/addImage() call [ms] (steady clock; reported, never used in a decision).
  double max_call_ms = 0.0;
  double median_image_call_ms = 0.0;        ///< median addImage() call [ms] (to ±0.5 %, MedianHistogram)
  /// Where the time went [s] (steady clock; reported only): decoding images (on the prefetch
  /// thread), the caller's thread in addImage() / addImu(), waiting for the prefetch thread, and
  /// waiting at the end for the back-end (pipelined and real-time modes).
  double image_load_s = 0.0, image_calls_s = 0.0, imu_calls_s = 0.0, reader_wait_s = 0.0, flush_s = 0.0;
  double backend_wait_s = 0.0;  ///< the caller waiting for the back-end (Estimator::predictionWaitSeconds)
  /// CPU time per thread [s]: the caller's (front-end; everything when sequential), the
  /// estimator's pipeline thread (back-end, pipelined mode), the prefetch thread (decoding). On
  /// an idle machine with enough cores the wall time approaches the largest of them.
  double caller_cpu_s = 0.0, backend_cpu_s = 0.0, prefetch_cpu_s = 0.0;
  /// The run was stopped early by `stop_requested`: everything read until then was processed
  /// and flushed, the rest of the dataset was not read.
  bool interrupted = false;
  /// Reading the dataset failed part-way (the reader threw): why; the outputs cover the data
  /// before it. Empty when the stream was read to its end (or the run was interrupted).
  std::string stream_failure;
  /// Master-camera images after the last IMU sample (none of them can be used; also an event).
  int images_after_imu_end = 0;
};

/// Feeds every measurement of `reader` (from its current position) to a new Estimator on the
/// reader's rig (rigFromDataset: its sensor.yaml calibrations, IMU noise overridden only by
/// keys set in options.imu.noise_overrides). A
/// prefetch thread reads the stream and decodes the master camera's images a few frames ahead
/// (the reader is busy until the call returns); the order and content are those of reader.next().
/// `progress` (optional) is called with the fraction done every ~1 %. With options.realtime the
/// measurements are played back at `realtime_speed` × their recorded rate (wall clock), as a
/// live sensor would deliver them, and the run ends with Estimator::flush(). `sinks`: see
/// DatasetRunSinks. `stop_requested` (optional) is polled on the calling thread before every
/// measurement (and every 50 ms while real-time playback waits): once it returns true nothing
/// more is read, what was handed over is processed, and the result has `interrupted` set
/// (`msvio run` stops on SIGINT/SIGTERM this way; the library installs no signal handler).
/// An exception on the prefetch or estimator threads never escapes them: an image whose
/// decoder throws is skipped like an undecodable one, a throwing stream ends the run early
/// (`stream_failure`), a throwing back-end step resets the estimator (estimator.h).
Result<DatasetRunResult> runEstimatorOnDataset(DatasetReader& reader, const EstimatorOptions& options,
                                               const std::function<void(double)>& progress = nullptr,
                                               double realtime_speed = 1.0,
                                               const DatasetRunSinks& sinks = {},
                                               const std::function<bool()>& stop_requested = nullptr);
/// The same with the sensors described by `rig` instead of the dataset's sensor.yaml files
/// (e.g. a Kalibr calibration, readKalibrRig). Its cameras must match the dataset's images.
Result<DatasetRunResult> runEstimatorOnDataset(DatasetReader& reader, const Rig& rig, const EstimatorOptions& options,
                                               const std::function<void(double)>& progress = nullptr,
                                               double realtime_speed = 1.0,
                                               const DatasetRunSinks& sinks = {},
                                               const std::function<bool()>& stop_requested = nullptr);

}  // namespace msvio
