#include "msvio/pipeline/dataset_runner.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <ctime>
#include <exception>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <variant>
#include <vector>

#include <fmt/format.h>

#include "msvio/core/bounded_queue.h"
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

/// Reads the dataset's merged stream and decodes the images of the cameras the estimator uses (the
/// master's; every camera's with multicamera.mode on) on its own thread,
/// a few images ahead of the estimator (PNG decoding is a large share of an offline run). The
/// reader is used by this thread only while it runs; items come out in stream order, none is
/// dropped, so the estimator sees exactly what a plain read loop would give it.
///
/// The items travel in batches through the project's one bounded queue (core/bounded_queue.h):
/// a batch ends after a decoded image or after kBatchItems items, so a queue of kImagesAhead
/// batches holds at most kImagesAhead decoded images (~1 MB of 752×480 grey) and at most
/// kImagesAhead × kBatchItems measurements of an image-less stretch — and the two threads meet
/// once per image instead of once per IMU sample.
class Prefetcher {
 public:
  struct Item {
    Measurement m;
    bool has_image = false;  // a frame of a camera in use: image / status below
    ImageFrame image;
    Status status;
    // The depth camera's image (depth_camera below): its depth frame, when one was associated.
    bool has_depth = false;
    DepthFrame depth;
    Status depth_status;  // decoding it failed: the image is used without depth
  };

  /// used[c]: camera c's images are decoded (the others are skipped). depth_camera (−1: none): the
  /// camera whose images get the depth frame registered to it — the one of the same stamp, or the
  /// nearest within depth_tol_ns (before or after the image in the stream).
  Prefetcher(DatasetReader& reader, std::vector<char> used, int depth_camera = -1, Timestamp depth_tol_ns = 0)
      : reader_(reader), used_(std::move(used)), depth_camera_(depth_camera), depth_tol_ns_(depth_tol_ns) {
    thread_ = std::thread([this] { run(); });
  }
  ~Prefetcher() { stop(); }

  /// Stops the reader thread (at once if it waits for room, else after the item it is reading)
  /// and waits for it to end. An interrupted run stops it before the stream ended: only after
  /// this may the statistics below be read (the thread writes them until it ends).
  void stop() {
    batches_.close();
    if (thread_.joinable()) thread_.join();
  }

  /// The next item in stream order; false at the end of the stream.
  bool pop(Item& out) {
    while (next_ >= current_.items.size()) {
      if (current_.last) return false;
      const auto t = std::chrono::steady_clock::now();
      std::optional<Batch> b = batches_.pop();
      wait_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
      if (!b) return false;  // stopped
      batches_.done();
      current_ = std::move(*b);
      next_ = 0;
    }
    out = std::move(current_.items[next_++]);
    return true;
  }

  double loadSeconds() const { return load_s_; }  // call after stop()
  int depthAttached() const { return depth_attached_; }  // call after stop()
  double cpuSeconds() const { return cpu_s_; }     // call after stop()
  double waitSeconds() const { return wait_s_; }
  /// Why the stream ended early (reading it threw); empty when it was read to its end.
  const std::string& failure() const { return failure_; }  // call after stop()

 private:
  struct Batch {
    std::vector<Item> items;
    bool last = false;  // the stream ends after these items
  };
  static constexpr size_t kImagesAhead = 3;
  static constexpr size_t kBatchItems = 1024;  // an image-less stretch of IMU samples

  // An exception must not leave this thread (std::terminate, nothing written): one from
  // decoding an image skips that frame like any undecodable image; one from reading the stream
  // ends the stream, and the run reports it (DatasetRunResult::stream_failure).
  void run() {
    Batch batch;
    try {
      readAll(batch);
    } catch (const std::exception& e) {
      failure_ = e.what();
    } catch (...) {
      failure_ = "unknown exception";
    }
    cpu_s_ = threadCpuSeconds();
    batch.last = true;
    batches_.push(std::move(batch));  // discarded when stopped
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

  void loadDepth(const DepthFrameRef& ref, Item& item) {
    const auto t = std::chrono::steady_clock::now();
    item.has_depth = true;
    try {
      auto d = reader_.loadDepth(ref);
      if (d.ok()) {
        item.depth = std::move(d).value();
      } else {
        item.depth_status = d.status();
      }
    } catch (const std::exception& e) {
      std::string what = e.what();
      while (!what.empty() && std::isspace(static_cast<unsigned char>(what.back()))) what.pop_back();
      item.depth_status =
          Status::Errorf("depth image {} cannot be decoded ({}): its image is used without depth",
                         reader_.depthPath(ref), what);
    }
    if (!item.depth_status.ok()) {
      item.has_depth = false;
    } else {
      ++depth_attached_;
    }
    load_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
  }

  bool isDepthOfCamera(const Measurement& m) const {
    const auto* d = std::get_if<DepthFrameRef>(&m);
    if (!d || depth_camera_ < 0) return false;
    const auto& cams = reader_.depthCameras();
    return d->depth_id >= 0 && d->depth_id < static_cast<int>(cams.size()) &&
           cams[static_cast<size_t>(d->depth_id)].camera_index == depth_camera_;
  }

  /// Appends to `batch`, handing it over when full or after a decoded image; false: stopped.
  bool emit(Batch& batch, Item&& item, bool ends_batch) {
    batch.items.push_back(std::move(item));
    if (ends_batch || batch.items.size() >= kBatchItems) {
      batches_.push(std::move(batch));      // waits while kImagesAhead batches are queued
      if (batches_.closed()) return false;  // stopped
      batch = Batch();
    }
    return true;
  }

  /// Reads into `batch`, handing each full one over; what is left in `batch` when the stream
  /// ends (or reading throws) is the last batch.
  ///
  /// The depth camera's image is held back until its depth frame is known: the items after it
  /// wait (in order) until a depth frame of its camera within depth_tol_ns comes or an item past
  /// that tolerance does; it then gets the nearer of that depth frame and the last one before it
  /// (if within the tolerance), and goes out with the waiting items after it, so the stream order
  /// is unchanged. Every depth frame stays in the stream too (the runner counts them).
  void readAll(Batch& batch) {
    std::optional<Item> held;             // the depth camera's image waiting for its depth
    std::vector<Item> waiting;            // the items after it
    std::optional<DepthFrameRef> before;  // the newest depth frame of the camera not yet given
    auto release = [&](const std::optional<DepthFrameRef>& after) {
      // The nearer candidate within the tolerance (same stamp wins; a tie: the earlier one).
      const Timestamp t = std::get<CameraFrameRef>(held->m).t_ns;
      std::optional<DepthFrameRef> pick;
      auto dist = [t](const DepthFrameRef& d) { return d.t_ns > t ? d.t_ns - t : t - d.t_ns; };
      if (before && dist(*before) <= depth_tol_ns_) pick = before;
      if (after && dist(*after) <= depth_tol_ns_ && (!pick || dist(*after) < dist(*pick))) pick = after;
      if (pick) {
        loadDepth(*pick, *held);
        held->depth.cam_id = depth_camera_;
        if (before && pick->t_ns == before->t_ns) before.reset();
      }
      bool ok = emit(batch, std::move(*held), true);
      held.reset();
      for (Item& w : waiting) ok = ok && emit(batch, std::move(w), w.has_image);
      waiting.clear();
      return ok;
    };
    for (;;) {
      Item item;
      if (!reader_.next(item.m)) {
        if (held) release(std::nullopt);
        return;
      }
      const Timestamp t_item = stampOf(item.m);
      const bool depth_of_camera = isDepthOfCamera(item.m);
      bool is_image = false, depth_camera_image = false;
      if (const auto* ref = std::get_if<CameraFrameRef>(&item.m);
          ref && ref->cam_id >= 0 && ref->cam_id < static_cast<int>(used_.size()) && used_[static_cast<size_t>(ref->cam_id)]) {
        // Only the cameras the estimator uses are decoded.
        item.has_image = true;
        load(*ref, item);
        is_image = true;
        depth_camera_image = ref->cam_id == depth_camera_;
      }
      if (held) {
        const Timestamp t_held = std::get<CameraFrameRef>(held->m).t_ns;
        if (depth_of_camera && t_item <= t_held + depth_tol_ns_) {
          const DepthFrameRef d = std::get<DepthFrameRef>(item.m);
          const bool before_nearer = before && t_held - before->t_ns < d.t_ns - t_held;
          if (!release(d)) return;
          if (before_nearer) before = d;  // not given: a later image may take it
          if (!emit(batch, std::move(item), false)) return;
          continue;
        }
        if (t_item <= t_held + depth_tol_ns_ && !depth_camera_image) {
          waiting.push_back(std::move(item));
          continue;
        }
        if (!release(std::nullopt)) return;
      }
      if (depth_of_camera) before = std::get<DepthFrameRef>(item.m);
      if (depth_camera_image) {
        held = std::move(item);
        continue;
      }
      if (!emit(batch, std::move(item), is_image)) return;
    }
  }

  DatasetReader& reader_;
  const std::vector<char> used_;
  const int depth_camera_;
  const Timestamp depth_tol_ns_;
  int depth_attached_ = 0;  // prefetch thread until it ends
  BoundedQueue<Batch> batches_{kImagesAhead};
  Batch current_;    // consumer: the batch being handed out, from items[next_]
  size_t next_ = 0;  // consumer
  double load_s_ = 0.0, wait_s_ = 0.0, cpu_s_ = 0.0;  // load_s_, cpu_s_: prefetch thread until it ends
  std::string failure_;                               // prefetch thread until it ends
  std::thread thread_;                                // last member: started after the others exist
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
    std::vector<char> used(reader.cameras().size(), 0);
    for (size_t c = 0; c < used.size(); ++c) used[c] = (*est)->usesCamera(static_cast<int>(c)) ? 1 : 0;
    const Timestamp depth_tol =
        static_cast<Timestamp>(std::llround(options.odometry.aux.depth_image.sync_tolerance_s * 1e9));
    Prefetcher prefetch(reader, std::move(used), (*est)->depthCamera(), depth_tol);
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
      } else if (std::holds_alternative<DepthFrameRef>(m)) {
        ++out.depth_frames;  // used (associated with its image by the prefetcher) or ignored
      } else if (item.has_image) {
        ++out.images;
        if (!item.depth_status.ok()) {
          ++out.input_errors;
          std::lock_guard<std::mutex> lk(events_mu);
          if (out.input_errors <= 20) out.events.push_back("input: " + item.depth_status.message());
        }
        if (item.status.ok()) {
          const DepthFrame* depth = item.has_depth ? &item.depth : nullptr;
          auto [st, ms] = timed([&] { return (*est)->addImage(item.image, depth); });
          s = st;
          image_call_ms.add(ms);
          out.image_calls_s += ms * 1e-3;
        } else {
          s = item.status;
        }
        item.image = ImageFrame();  // the pixels are not needed any more
        item.depth = DepthFrame();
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
    out.depth_frames_used = prefetch.depthAttached();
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
  out.backend_wait_s = (*est)->predictionWaitSeconds();
  out.median_image_call_ms = image_call_ms.median();
  out.dropped_keyframes = (*est)->droppedKeyframes();
  out.pseudo_keyframes_not_derotated = (*est)->notDerotatedPseudoKeyframes();
  if (out.pseudo_keyframes_not_derotated > 0) {
    out.events.push_back(fmt::format("multicamera: {} pseudo-keyframes interpolated without derotation "
                                     "(multicamera.derotate: no IMU samples across their frames)",
                                     out.pseudo_keyframes_not_derotated));
  }
  out.resets = (*est)->resets();
  out.calibration = (*est)->calibration();
  out.acc_scale = (*est)->accScale();
  out.imu_intrinsics = (*est)->imuIntrinsics();
  out.segments = (*est)->segments();
  out.aux = (*est)->finalStream();
  out.switch_stats = (*est)->switchStats();
  if (out.range_samples_ignored > 0) {
    out.events.push_back(fmt::format("input: {} rangefinder readings ignored (estimator.aux.mode: off)",
                                     out.range_samples_ignored));
  }
  if (out.depth_frames > out.depth_frames_used) {
    out.depth_frames_ignored = out.depth_frames - out.depth_frames_used;
    out.events.push_back(
        (*est)->depthCamera() < 0
            ? fmt::format("input: {} depth frames ignored (the auxiliary velocity does not use depth: "
                          "estimator.aux.mode / velocity_source)",
                          out.depth_frames_ignored)
            : fmt::format("input: {} depth frames ignored (undecodable, not camera {}'s, or no image of it "
                          "within {:.1f} ms)",
                          out.depth_frames_ignored, (*est)->depthCamera(),
                          options.odometry.aux.depth_image.sync_tolerance_s * 1e3));
  }
  {
    const Estimator::DepthUse& du = (*est)->depthUse();
    out.depth_images_without_depth = du.images_without_depth;
    out.depth_lookup = du.lookup;
  }
  out.aux_stats = (*est)->auxStats();
  out.final_status = (*est)->status();
  return out;
}

}  // namespace msvio
