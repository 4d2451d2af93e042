#pragma once
/// @file The estimator's threading shell (STYLE 4: threads outside the synchronous core). Every
/// mode runs the same stages in the same order through the same two hand-overs (StageLink):
///
///   front-end stage ──[stage link]──▶ back-end bookkeeping ──[job link]──▶ back-end jobs
///   (caller's thread)                 (addImu / addFrame)                  (keyframe, reset)
///
///   mode        stage link                        job link
///   sequential  inline                            inline
///   pipelined   pipeline thread, blocks at 4096   inline (on the pipeline thread)
///   real-time   inline (caller's thread)          worker thread, newest keyframe replaces a waiting one
///
/// The one back-end → front-end feedback, the gyro bias of the rotation prediction (eq. 3.1-3.2),
/// is taken offline at a position fixed by the data — image n uses the bias the back-end had as
/// it began image n − kPredictionLagImages — so the pipelined and sequential runs are bit for bit
/// the same (docs/pipeline.md, "Two stages"); real-time mode reads it live.

#include <Eigen/Core>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <variant>

#include "msvio/core/measurements.h"
#include "msvio/pipeline/backend_stage.h"
#include "msvio/pipeline/estimator_options.h"
#include "msvio/pipeline/stage_link.h"
#include "msvio/pipeline/stage_packets.h"

namespace msvio {

/// The prediction bias as the back-end stage began each of its latest images: written by the
/// back-end, read (waiting if needed) by the front-end. Not a queue: a view that the front-end
/// reads at a fixed distance behind the images it has handed over.
class PredictionFeedback {
 public:
  /// lag: how many images the front-end's reading trails the images it handed over [-].
  explicit PredictionFeedback(int lag) : lag_(lag) {}
  /// Back-end: it begins its next image with gyro bias b_w.
  void imageBegun(const Eigen::Vector3d& b_w);
  /// Front-end: the bias for the image after the first `handed` ones (zero within the first
  /// `lag` images); waits until the back-end has begun image handed − lag.
  Eigen::Vector3d forImage(int64_t handed);
  /// Wall time the front-end spent waiting in forImage() [s]: reported only (pipelined runs: the
  /// caller stalled by the back-end).
  double waitSeconds() const;

 private:
  const int lag_;
  double wait_s_ = 0.0;  // guarded by mu_
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Eigen::Vector3d> views_;  // the last lag_ + 1, the newest for image begun_ - 1
  int64_t begun_ = 0;
};

class StageShell {
 public:
  enum class Mode { kSequential, kPipelined, kRealtime };
  /// realtime, else pipelined, else sequential (EstimatorOptions::realtime, ::pipelined).
  static Mode modeOf(const EstimatorOptions& options);

  /// The front-end may run this many images ahead of the back-end: one keyframe period (a
  /// keyframe every ~2 images), so a keyframe's optimization overlaps the tracking of both.
  static constexpr int kPredictionLagImages = 2;
  /// Pipelined: the caller waits while this many items are queued (an image-less stretch of IMU
  /// samples cannot queue without limit); nothing is dropped.
  static constexpr size_t kStageQueueCapacity = 4096;
  /// Real-time: jobs queued at most. Keyframes never take more than one place (a newer one
  /// replaces a waiting one); the rest are resets, which only a back-end stalled for seconds
  /// could pile up this far — then the oldest goes (an event says so) rather than the camera
  /// thread stalling.
  static constexpr size_t kJobQueueCapacity = 64;

  /// backend: the stage the links feed (outlives the shell); its job link is set here.
  StageShell(Mode mode, BackendStage& backend);
  /// Stops the pipeline thread first (it may feed the job link), then the real-time worker.
  ~StageShell() = default;

  Mode mode() const { return mode_; }
  /// The gyro bias for the next image's rotation prediction (pipelined: may wait for the back-end).
  Eigen::Vector3d predictionBias();
  /// Hand-over of the front-end's output to the back-end stage, in stream order.
  void handImu(const ImuSample& s);
  void handImage(FrontendResult r);
  /// A rangefinder reading (IMU clock), in stream order with the rest.
  void handRange(const RangeSample& s);
  /// Waits until the back-end has processed everything handed to it (sequential: at once).
  void flush();
  /// CPU time of the pipeline thread (pipelined mode; 0 otherwise) [s]: reported only.
  double pipelineCpuSeconds() const { return stage_.threadCpuSeconds(); }
  /// Wall time the caller waited for the prediction bias (PredictionFeedback::waitSeconds) [s].
  double predictionWaitSeconds() const { return feedback_.waitSeconds(); }

 private:
  using StageItem = std::variant<ImuSample, FrontendResult, RangeSample>;
  void consume(StageItem& item);

  const Mode mode_;
  BackendStage& backend_;
  PredictionFeedback feedback_{kPredictionLagImages};
  int64_t images_handed_ = 0;  // front-end side only
  // Declared in this order so that the stage link (whose thread feeds the job link) stops first.
  StageLink<BackendJob> jobs_;
  StageLink<StageItem> stage_;
};

}  // namespace msvio
