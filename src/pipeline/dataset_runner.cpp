#include "msvio/pipeline/dataset_runner.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <condition_variable>
#include <ctime>
#include <deque>
#include <exception>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <variant>

#include <fmt/format.h>

#include "msvio/io/rig_io.h"

namespace msvio {

namespace {

double threadCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

Timestamp stampOf(const Measurement& m) {
  return std::visit([](const auto& x) { return x.t_ns; }, m);
}

/// Master-camera frames after the last IMU sample: no IMU covers them, so none can be used.
int imagesAfterImuEnd(const DatasetReader& reader, int camera) {
  if (camera >= static_cast<int>(reader.cameras().size()) || reader.imuSamples().empty()) return 0;
  const std::vector<Timestamp>& t = reader.imageTimes(camera);
  const Timestamp imu_end = reader.imuSamples().back().t_ns;
  return static_cast<int>(t.end() - std::upper_bound(t.begin(), t.end(), imu_end));
}

/// Reads the dataset's merged stream and decodes the master camera's images on its own thread,
/// a few images ahead of the estimator (PNG decoding is a large share of an offline run). The
/// reader is used by this thread only while it runs; items come out in stream order, none is
/// dropped, so the estimator sees exactly what a plain read loop would give it.
class Prefetcher {
 public:
  struct Item {
    Measurement m;
    bool has_image = false;  // a master-camera frame: image / status below
    ImageFrame image;
    Status status;
  };

  Prefetcher(DatasetReader& reader, int camera) : reader_(reader), camera_(camera) {
    thread_ = std::thread([this] { run(); });
  }
  ~Prefetcher() { stop(); }

  /// Stops the reader thread (at once if it waits for room, else after the item it is reading)
  /// and waits for it to end. An interrupted run stops it before the stream ended: only after
  /// this may the statistics below be read (the thread writes them until it ends).
  void stop() {
    {
      std::lock_guard<std::mutex> lk(mu_);
      stop_ = true;
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
  }

  /// The next item in stream order; false at the end of the stream.
  bool pop(Item& out) {
    std::unique_lock<std::mutex> lk(mu_);
    if (queue_.empty() && !done_) {
      const auto t = std::chrono::steady_clock::now();
      cv_.wait(lk, [this] { return !queue_.empty() || done_; });
      wait_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
    }
    if (queue_.empty()) return false;
    // The reader thread waits for room: fewer than kItemsAhead items and, for an image, fewer
    // than kImagesAhead images. Only a pop that changes one of those can wake it (waking it for
    // every IMU sample would make it re-check and sleep again, ten times per image).
    const bool room = queue_.front().has_image || queue_.size() >= kItemsAhead;
    out = std::move(queue_.front());
    queue_.pop_front();
    if (out.has_image) --images_queued_;
    lk.unlock();
    if (room) cv_.notify_all();
    return true;
  }

  double loadSeconds() const { return load_s_; }  // call after stop()
  double cpuSeconds() const { return cpu_s_; }     // call after stop()
  double waitSeconds() const { return wait_s_; }
  /// Why the stream ended early (reading it threw); empty when it was read to its end.
  const std::string& failure() const { return failure_; }  // call after stop()

 private:
  static constexpr int kImagesAhead = 3;        // 752×480 grey: ~1 MB in flight
  static constexpr size_t kItemsAhead = 4096;  // an image-less stretch of IMU samples

  // An exception must not leave this thread (std::terminate, nothing written): one from
  // decoding an image skips that frame like any undecodable image; one from reading the stream
  // ends the stream, and the run reports it (DatasetRunResult::stream_failure).
  void run() {
    try {
      readAll();
    } catch (const std::exception& e) {
      failure_ = e.what();
    } catch (...) {
      failure_ = "unknown exception";
    }
    std::lock_guard<std::mutex> lk(mu_);
    cpu_s_ = threadCpuSeconds();
    done_ = true;
    cv_.notify_all();
  }

  void load(const CameraFrameRef& ref, Item& item) {
    const auto t = std::chrono::steady_clock::now();
    try {
      auto img = reader_.loadImage(ref);
      if (img.ok()) {
        item.image = std::move(img).value();
      } else {
        item.status = img.status();
      }
    } catch (const std::exception& e) {
      std::string what = e.what();  // OpenCV's messages end in a newline
      while (!what.empty() && std::isspace(static_cast<unsigned char>(what.back()))) what.pop_back();
      item.status = Status::Errorf("image {} cannot be decoded ({}): frame skipped", reader_.imagePath(ref), what);
    }
    load_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  }

  void readAll() {
    for (;;) {
      Item item;
      if (!reader_.next(item.m)) break;
      if (const auto* ref = std::get_if<CameraFrameRef>(&item.m); ref && ref->cam_id == camera_) {
        // Only the camera the estimator uses is decoded.
        item.has_image = true;
        load(*ref, item);
      }
      std::unique_lock<std::mutex> lk(mu_);
      cv_.wait(lk, [&] {
        return stop_ || (queue_.size() < kItemsAhead && (!item.has_image || images_queued_ < kImagesAhead));
      });
      if (stop_) return;
      if (item.has_image) ++images_queued_;
      queue_.push_back(std::move(item));
      lk.unlock();
      cv_.notify_all();
    }
  }

  DatasetReader& reader_;
  const int camera_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Item> queue_;
  int images_queued_ = 0;
  bool done_ = false, stop_ = false;
  double load_s_ = 0.0, wait_s_ = 0.0, cpu_s_ = 0.0;  // load_s_, cpu_s_: prefetch thread until it ends
  std::string failure_;                               // prefetch thread until it ends
  std::thread thread_;
};

/// Connects the estimator's outputs to `out` (or to the sinks that take them) and sizes the kept
/// outputs once from the dataset. `events_mu` guards out.events: in real-time mode back-end events
/// arrive on the back-end thread, input errors on the caller's.
void connectOutputs(Estimator& est, const DatasetReader& reader, const EstimatorOptions& options,
                    const DatasetRunSinks& sinks, std::mutex& events_mu, DatasetRunResult& out) {
  // Outputs not given to a sink are kept for the caller (~1.1 MB per minute of a 20 Hz / 200 Hz
  // recording): sized once from the dataset, so a long run grows its memory linearly as they
  // fill, without the copies and left-behind buffers of repeated vector growth.
  const size_t master_frames = options.master_camera < static_cast<int>(reader.cameras().size())
                                   ? reader.imageTimes(options.master_camera).size()
                                   : 0;
  if (!sinks.keyframe) {
    out.keyframes.reserve(master_frames);
    out.covariances.reserve(master_frames);
    out.velocities.reserve(master_frames);
    out.keyframe_segments.reserve(master_frames);
  }
  if (!sinks.imu_rate) out.imu_rate.reserve(reader.imuSamples().size());
  est.setKeyframeCallback([&out, &sinks](const OdometryOutput& o) {
    ++out.keyframes_published;
    if (sinks.keyframe) {
      sinks.keyframe(o);
      return;
    }
    out.keyframes.push_back({o.t_ns, Pose(o.state.q, o.state.p)});
    // Only the [δp, δθ] block is kept (what the covariance file holds): 288 instead of 1800
    // bytes per keyframe over a long run.
    out.covariances.push_back(o.covariance.rows() >= 6 ? Eigen::MatrixXd(o.covariance.topLeftCorner(6, 6))
                                                       : Eigen::MatrixXd());
    out.velocities.push_back(o.state.v);
    out.keyframe_segments.push_back(o.segment);
  });
  est.setTimingCallback([&out, &sinks](const KeyframeTiming& t) {
    out.timing_stats.add(t);
    if (sinks.timing) {
      sinks.timing(t);
    } else {
      out.timings.push_back(t);
    }
  });
  est.setImuRateCallback([&out, &sinks](const OdometryOutput& o) {
    ++out.imu_rate_published;
    if (sinks.imu_rate) {
      sinks.imu_rate(o);
    } else {
      out.imu_rate.push_back({o.t_ns, Pose(o.state.q, o.state.p)});
    }
  });
  est.setEventCallback([&out, &events_mu](Timestamp t, const std::string& e) {
    std::lock_guard<std::mutex> lk(events_mu);
    out.events.push_back(fmt::format("{:.3f}: {}", toSec(t), e));
  });
}

/// Lists, with the run's events, what the reader dropped while indexing (missing image files,
/// out-of-order or duplicate stamps, malformed rows: they never reach the estimator) and the
/// images that come after the IMU stream ends.
void listInputProblems(const DatasetReader& reader, int master_camera, DatasetRunResult& out) {
  constexpr size_t kMaxListedWarnings = 20;
  const auto& warnings = reader.warnings();
  for (size_t i = 0; i < std::min(warnings.size(), kMaxListedWarnings); ++i) {
    out.events.push_back("input: " + warnings[i].message);
  }
  if (warnings.size() > kMaxListedWarnings) {
    out.events.push_back(fmt::format("input: ... {} more reader warnings", warnings.size() - kMaxListedWarnings));
  }
  out.images_after_imu_end = imagesAfterImuEnd(reader, master_camera);
  if (out.images_after_imu_end > 0) {
    out.events.push_back(fmt::format("input: the IMU stream ends at {:.3f} s, before the last {} images (up to {:.3f} s): "
                                     "they cannot be used",
                                     toSec(reader.imuSamples().back().t_ns), out.images_after_imu_end,
                                     toSec(reader.imageTimes(master_camera).back())));
  }
}

}  // namespace

Result<DatasetRunResult> runEstimatorOnDataset(DatasetReader& reader, const EstimatorOptions& options,
                                               const std::function<void(double)>& progress,
                                               double realtime_speed, const DatasetRunSinks& sinks,
                                               const std::function<bool()>& stop_requested) {
  return runEstimatorOnDataset(reader, rigFromDataset(reader), options, progress, realtime_speed, sinks,
                               stop_requested);
}

Result<DatasetRunResult> runEstimatorOnDataset(DatasetReader& reader, const Rig& rig, const EstimatorOptions& options,
                                               const std::function<void(double)>& progress,
                                               double realtime_speed, const DatasetRunSinks& sinks,
                                               const std::function<bool()>& stop_requested) {
  if (options.realtime && !(realtime_speed > 0.0)) {
    return Status::Errorf("runEstimatorOnDataset: realtime_speed {} must be positive", realtime_speed);
  }
  auto est = Estimator::create(options, rig);
  if (!est.ok()) return est.status();
  DatasetRunResult out;
  out.imu_noise = (*est)->imuOptions().describeNoise((*est)->rig().imu_source);
  std::mutex events_mu;  // guards out.events (connectOutputs)
  connectOutputs(**est, reader, options, sinks, events_mu, out);
  listInputProblems(reader, options.master_camera, out);
  const size_t total = std::max<size_t>(reader.size(), 1);
  size_t done = 0, next_report = 0;
  using Clock = std::chrono::steady_clock;
  const Clock::time_point wall0 = Clock::now();
  std::optional<Timestamp> data0;
  // A histogram, not one value per image: memory stays flat however long the run.
  MedianHistogram image_call_ms;
  auto timed = [&out](auto&& call) {
    const Clock::time_point t = Clock::now();
    Status st = call();
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t).count();
    out.max_call_ms = std::max(out.max_call_ms, ms);
    return std::make_pair(st, ms);
  };
  const double cpu0 = threadCpuSeconds();
  auto stopping = [&] {
    if (stop_requested && !out.interrupted && stop_requested()) out.interrupted = true;
    return out.interrupted;
  };
  {
    Prefetcher prefetch(reader, options.master_camera);
    Prefetcher::Item item;
    while (!stopping() && prefetch.pop(item)) {
      const Measurement& m = item.m;
      if (options.realtime) {
        // Live playback: a measurement is handed over when its time has come (in short sleeps,
        // so that a stop request is seen within 50 ms even across a long pause in the data).
        const Timestamp t = stampOf(m);
        if (!data0) data0 = t;
        const auto due = wall0 + std::chrono::nanoseconds(static_cast<int64_t>(static_cast<double>(t - *data0) /
                                                                                realtime_speed));
        while (Clock::now() < due && !stopping()) {
          std::this_thread::sleep_until(std::min(due, Clock::now() + std::chrono::milliseconds(50)));
        }
        if (out.interrupted) break;
      }
      Status s;
      if (const auto* imu = std::get_if<ImuSample>(&m)) {
        ++out.imu_samples;
        auto [st, ms] = timed([&] { return (*est)->addImu(*imu); });
        s = st;
        out.imu_calls_s += ms * 1e-3;
      } else if (const auto* range = std::get_if<RangeSample>(&m)) {
        ++out.range_samples;
        if ((*est)->auxEnabled()) {
          s = (*est)->addRange(*range);
        } else {
          ++out.range_samples_ignored;
        }
      } else if (item.has_image) {
        ++out.images;
        if (item.status.ok()) {
          auto [st, ms] = timed([&] { return (*est)->addImage(item.image); });
          s = st;
          image_call_ms.add(ms);
          out.image_calls_s += ms * 1e-3;
        } else {
          s = item.status;
        }
        item.image = ImageFrame();  // the pixels are not needed any more
      }
      if (!s.ok()) {
        // Pipelined: let the back-end catch up first, so the event list has the same order as a
        // sequential run (the error belongs after everything before this measurement).
        if (!options.realtime) (*est)->flush();
        ++out.input_errors;
        std::lock_guard<std::mutex> lk(events_mu);
        if (out.input_errors <= 20) out.events.push_back("input: " + s.message());
      }
      if (progress && ++done >= next_report) {
        progress(static_cast<double>(done) / static_cast<double>(total));
        next_report = done + total / 100 + 1;
      }
    }
    prefetch.stop();  // before reading its statistics (still running if the run was interrupted)
    out.image_load_s = prefetch.loadSeconds();
    out.reader_wait_s = prefetch.waitSeconds();
    out.prefetch_cpu_s = prefetch.cpuSeconds();
    if (!out.interrupted && !prefetch.failure().empty()) {
      out.stream_failure = "reading " + reader.root() + " failed: " + prefetch.failure();
      out.events.push_back("input: " + out.stream_failure + ": the run ends here");
    }
  }
  const Clock::time_point t_flush = Clock::now();
  (*est)->flush();
  out.flush_s = std::chrono::duration<double>(Clock::now() - t_flush).count();
  out.caller_cpu_s = threadCpuSeconds() - cpu0;
  out.backend_cpu_s = (*est)->backendThreadCpuSeconds();
  out.median_image_call_ms = image_call_ms.median();
  out.dropped_keyframes = (*est)->droppedKeyframes();
  out.resets = (*est)->resets();
  out.calibration = (*est)->calibration();
  out.acc_scale = (*est)->accScale();
  out.segments = (*est)->segments();
  out.aux = (*est)->auxEnabled();
  out.switch_stats = (*est)->switchStats();
  if (out.range_samples_ignored > 0) {
    out.events.push_back(fmt::format("input: {} rangefinder readings ignored (estimator.aux.mode: off)",
                                     out.range_samples_ignored));
  }
  out.final_status = (*est)->status();
  return out;
}

}  // namespace msvio
