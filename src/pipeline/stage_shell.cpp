// The estimator's threading shell (pipeline/stage_shell.h): which hand-over has a thread in
// which mode, and the prediction feedback from the back-end to the front-end.
#include "msvio/pipeline/stage_shell.h"

#include <chrono>
#include <utility>

namespace msvio {

void PredictionFeedback::imageBegun(const Eigen::Vector3d& b_w) {
  {
    std::lock_guard<std::mutex> lk(mu_);
    views_.push_back(b_w);
    while (views_.size() > static_cast<size_t>(lag_) + 1) views_.pop_front();
    ++begun_;
  }
  cv_.notify_all();
}

Eigen::Vector3d PredictionFeedback::forImage(int64_t handed) {
  // Image n takes the bias the back-end had when it began image n - L. The back-end's work on
  // images n - L .. n - 1 (their keyframes' optimizations) comes after that point in the stream,
  // so it runs while the front-end tracks image n; sequentially the wait returns at once. Same
  // rule in both modes, so the same results.
  const int64_t want = handed - lag_;
  if (want < 0) return Eigen::Vector3d::Zero();
  std::unique_lock<std::mutex> lk(mu_);
  if (begun_ <= want) {
    const auto t0 = std::chrono::steady_clock::now();
    cv_.wait(lk, [&] { return begun_ > want; });
    wait_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  const int64_t first = begun_ - static_cast<int64_t>(views_.size());
  return views_[static_cast<size_t>(want - first)];
}

double PredictionFeedback::waitSeconds() const {
  std::lock_guard<std::mutex> lk(mu_);
  return wait_s_;
}

StageShell::Mode StageShell::modeOf(const EstimatorOptions& options) {
  if (options.realtime) return Mode::kRealtime;
  return options.pipelined ? Mode::kPipelined : Mode::kSequential;
}

StageShell::StageShell(Mode mode, BackendStage& backend)
    : mode_(mode),
      backend_(backend),
      jobs_(
          mode == Mode::kRealtime, kJobQueueCapacity, QueueOverflow::kDropOldest,
          [this](BackendJob& job) { backend_.runJob(job); },
          [this](BackendJob& job, const std::string& what) {
            backend_.recoverFromException(job.t_ns != 0 ? job.t_ns : job.frame.t_ns, what);
          }),
      stage_(
          mode == Mode::kPipelined, kStageQueueCapacity, QueueOverflow::kBlock,
          [this](StageItem& item) { consume(item); },
          [this](StageItem& item, const std::string& what) {
            const Timestamp t = std::visit([](const auto& m) { return m.t_ns; }, item);
            backend_.recoverFromException(t, what);
          }) {
  backend_.setJobLink(&jobs_);
  backend_.setImageBegunHook([this](const Eigen::Vector3d& b_w) { feedback_.imageBegun(b_w); });
}

void StageShell::consume(StageItem& item) {
  // Real-time mode: a job on the worker holds this lock only between its heavy steps.
  std::lock_guard<std::recursive_mutex> lk(backend_.mutex());
  if (auto* imu = std::get_if<ImuSample>(&item)) {
    backend_.addImu(*imu);
  } else if (auto* range = std::get_if<RangeSample>(&item)) {
    backend_.addRange(*range);
  } else {
    backend_.addFrame(std::get<FrontendResult>(item));
  }
}

Eigen::Vector3d StageShell::predictionBias() {
  if (mode_ == Mode::kRealtime) {
    std::lock_guard<std::recursive_mutex> lk(backend_.mutex());
    return backend_.latestGyroBias();  // live: whatever the back-end has published
  }
  return feedback_.forImage(images_handed_);
}

void StageShell::handImu(const ImuSample& s) { stage_.push(StageItem(s)); }

void StageShell::handImage(FrontendResult r) {
  ++images_handed_;
  stage_.push(StageItem(std::move(r)));
}

void StageShell::handRange(const RangeSample& s) { stage_.push(StageItem(s)); }

void StageShell::flush() {
  stage_.flush();
  jobs_.flush();
}

}  // namespace msvio
