// The Estimator's threads and the hand-over between its two stages (estimator.h, docs/pipeline.md):
// the real-time back-end worker, the pipelined back-end thread, flush(), the prediction view the
// front-end takes from the back-end, and the guard that turns a back-end exception into a reset.
#include <algorithm>
#include <ctime>
#include <exception>
#include <mutex>

#include <fmt/format.h>

#include "msvio/pipeline/estimator.h"

namespace msvio {

void Estimator::submit(BackendJob job) {
  if (!options_.realtime) {
    runJob(job);  // offline: synchronous, in measurement order
    return;
  }
  {
    std::lock_guard<std::recursive_mutex> lk(mu_);
    if (job.kind == BackendJob::Kind::kKeyframe) {
      // At most one keyframe waits: the newest replaces it (its IMU factor spans both).
      for (auto it = jobs_.begin(); it != jobs_.end(); ++it) {
        if (it->kind != BackendJob::Kind::kKeyframe) continue;
        ++dropped_keyframes_;
        emit(it->frame.t_ns, fmt::format("keyframe at {} ns dropped: the back-end is still busy", it->frame.t_ns));
        jobs_.erase(it);
        break;
      }
    } else {
      // A reset makes the keyframes queued before it obsolete.
      jobs_.erase(std::remove_if(jobs_.begin(), jobs_.end(),
                                 [](const BackendJob& j) { return j.kind == BackendJob::Kind::kKeyframe; }),
                  jobs_.end());
    }
    jobs_.push_back(std::move(job));
  }
  cv_.notify_all();
}

void Estimator::runJob(BackendJob& job) {
  switch (job.kind) {
    case BackendJob::Kind::kKeyframe:
      finishKeyframe(job.frame, job.timing, job.t0);
      break;
    case BackendJob::Kind::kImuGap:
      {
        std::lock_guard<std::recursive_mutex> lk(mu_);
        coast_.reset();  // dead reckoning cannot cross the gap
      }
      if (window_) {
        reset(job.t_ns, job.why, false);
      } else {
        init_frames_.clear();
        emit(job.t_ns, job.why + ": initialization restarts after it");
      }
      break;
    case BackendJob::Kind::kVisualOutage:
      if (window_ && static_cast<int>(segments_.size()) - 1 == job.segment) reset(job.t_ns, job.why);
      break;
  }
}

void Estimator::workerLoop() {
  for (;;) {
    BackendJob job;
    {
      std::unique_lock<std::recursive_mutex> lk(mu_);
      cv_.wait(lk, [this] { return stop_ || !jobs_.empty(); });
      if (stop_) return;
      job = std::move(jobs_.front());
      jobs_.pop_front();
      busy_ = true;
    }
    try {
      runJob(job);
    } catch (const std::exception& e) {
      recoverFromException(job.t_ns != 0 ? job.t_ns : job.frame.t_ns, e.what());
    } catch (...) {
      recoverFromException(job.t_ns != 0 ? job.t_ns : job.frame.t_ns, "unknown exception");
    }
    {
      std::lock_guard<std::recursive_mutex> lk(mu_);
      busy_ = false;
    }
    cv_.notify_all();
  }
}

void Estimator::pipelineLoop() {
  for (;;) {
    StageItem item;
    {
      std::unique_lock<std::mutex> lk(pipe_mu_);
      pipe_cv_.wait(lk, [this] { return pipe_stop_ || !pipe_queue_.empty(); });
      if (pipe_stop_) return;
      const bool was_full = pipe_queue_.size() >= kPipeQueueCapacity;
      item = std::move(pipe_queue_.front());
      pipe_queue_.pop_front();
      pipe_busy_ = true;
      if (was_full) {
        lk.unlock();
        pipe_cv_.notify_all();  // addImu() may be waiting for room
      }
    }
    bool drained = false;
    {
      std::lock_guard<std::recursive_mutex> lk(mu_);
      if (auto* imu = std::get_if<ImuSample>(&item)) {
        guardedBackendImu(*imu);
      } else {
        guardedBackendImage(std::get<FrameResult>(item));
      }
    }
    {
      std::lock_guard<std::mutex> lk(pipe_mu_);
      pipe_busy_ = false;
      drained = pipe_queue_.empty();
      if (drained) {
        // Reported only (DatasetRunResult), and read after flush(), which returns only once the
        // queue is empty: reading the clock (a system call) when the queue runs dry is enough.
        timespec cpu{};
        clock_gettime(CLOCK_THREAD_CPUTIME_ID, &cpu);
        pipe_cpu_s_ = static_cast<double>(cpu.tv_sec) + 1e-9 * static_cast<double>(cpu.tv_nsec);
      }
    }
    // Waiters on pipe_cv_: flush() (an empty queue, notified here), addImu() (room, notified at
    // the pop above) and predictionGyroBias() (frames_begun_, notified by backendImage()).
    // Waking them after every IMU sample would only make them re-check and sleep again.
    if (drained) pipe_cv_.notify_all();
  }
}

void Estimator::flush() {
  if (pipelined()) {
    std::unique_lock<std::mutex> lk(pipe_mu_);
    pipe_cv_.wait(lk, [this] { return pipe_queue_.empty() && !pipe_busy_; });
    return;
  }
  if (!options_.realtime) return;
  std::unique_lock<std::recursive_mutex> lk(mu_);
  cv_.wait(lk, [this] { return jobs_.empty() && !busy_; });
}

Eigen::Vector3d Estimator::predictionGyroBias() {
  if (options_.realtime) {
    std::lock_guard<std::recursive_mutex> lk(mu_);
    return latest_b_w_;  // live: whatever the back-end has published
  }
  // Image n (frames_handed_) takes the bias the back-end had when it began image n - L. The
  // back-end's work on images n - L .. n - 1 (their keyframes' optimizations) comes after that
  // point in the stream, so it runs while the front-end tracks image n; sequentially the wait
  // returns at once. Same rule in both modes, so the same results.
  const int64_t n = frames_handed_, want = n - kPredictionLagImages;
  if (want < 0) return Eigen::Vector3d::Zero();
  std::unique_lock<std::mutex> lk(pipe_mu_);
  pipe_cv_.wait(lk, [&] { return frames_begun_ > want; });
  const int64_t first = frames_begun_ - static_cast<int64_t>(views_b_w_.size());
  return views_b_w_[static_cast<size_t>(want - first)];
}

void Estimator::beginBackendImage() {
  {
    // The view the front-end's next image predicts with (see predictionGyroBias()).
    std::lock_guard<std::mutex> lk(pipe_mu_);
    views_b_w_.push_back(latest_b_w_);
    while (views_b_w_.size() > static_cast<size_t>(kPredictionLagImages) + 1) views_b_w_.pop_front();
    ++frames_begun_;
  }
  pipe_cv_.notify_all();
}

void Estimator::guardedBackendImu(const ImuSample& s) {
  try {
    backendImu(s);
  } catch (const std::exception& e) {
    recoverFromException(s.t_ns, e.what());
  } catch (...) {
    recoverFromException(s.t_ns, "unknown exception");
  }
}

void Estimator::guardedBackendImage(FrameResult& r) {
  const int64_t begun = frames_begun_;  // written by this stage only
  try {
    backendImage(r);
  } catch (const std::exception& e) {
    recoverFromException(r.t_ns, e.what());
  } catch (...) {
    recoverFromException(r.t_ns, "unknown exception");
  }
  // The front-end's prediction for a later image waits for this image's view.
  if (frames_begun_ == begun) beginBackendImage();
}

void Estimator::recoverFromException(Timestamp t_ns, const std::string& what) {
  // An exception must never leave a thread (std::terminate): whatever threw (a solver, an
  // allocation, a user callback), the window may be half updated, so it is dropped as after a
  // failure and the estimator re-initializes. Nothing may escape from here either.
  try {
    reset(t_ns, "back-end error: " + what, /*imu_continuous=*/false);
  } catch (...) {
    // Only a throwing event callback gets here: reset() changes the state before it reports,
    // all but the status, and there is nobody left to tell.
    std::lock_guard<std::recursive_mutex> lk(mu_);
    status_ = EstimatorStatus::kLost;
  }
}

}  // namespace msvio
