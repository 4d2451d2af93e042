#include "msvio/pipeline/dataset_runner.h"

#include <algorithm>
#include <chrono>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>
#include <variant>

#include <fmt/format.h>

namespace msvio {

namespace {

Timestamp stampOf(const Measurement& m) {
  return std::visit([](const auto& x) { return x.t_ns; }, m);
}

}  // namespace

Result<DatasetRunResult> runEstimatorOnDataset(DatasetReader& reader, const EstimatorOptions& options,
                                               const std::function<void(double)>& progress,
                                               double realtime_speed) {
  if (options.realtime && !(realtime_speed > 0.0)) {
    return Status::Errorf("runEstimatorOnDataset: realtime_speed {} must be positive", realtime_speed);
  }
  auto est = Estimator::create(options, reader.cameras());
  if (!est.ok()) return est.status();
  DatasetRunResult out;
  (*est)->setKeyframeCallback([&out](const OdometryOutput& o) {
    out.keyframes.push_back({o.t_ns, Pose(o.state.q, o.state.p)});
    out.covariances.push_back(o.covariance);
    out.velocities.push_back(o.state.v);
    out.keyframe_segments.push_back(o.segment);
  });
  (*est)->setImuRateCallback([&out](const OdometryOutput& o) { out.imu_rate.push_back({o.t_ns, Pose(o.state.q, o.state.p)}); });
  // In real-time mode back-end events arrive on the back-end thread, input errors on this one.
  std::mutex events_mu;
  (*est)->setEventCallback([&out, &events_mu](Timestamp t, const std::string& e) {
    std::lock_guard<std::mutex> lk(events_mu);
    out.events.push_back(fmt::format("{:.3f}: {}", toSec(t), e));
  });
  // Rows the reader dropped while indexing (missing image files, out-of-order or duplicate
  // stamps, malformed rows) never reach the estimator: list them with the run's events.
  constexpr size_t kMaxListedWarnings = 20;
  const auto& warnings = reader.warnings();
  for (size_t i = 0; i < std::min(warnings.size(), kMaxListedWarnings); ++i) {
    out.events.push_back("input: " + warnings[i].message);
  }
  if (warnings.size() > kMaxListedWarnings) {
    out.events.push_back(fmt::format("input: ... {} more reader warnings", warnings.size() - kMaxListedWarnings));
  }
  const size_t total = std::max<size_t>(reader.size(), 1);
  size_t done = 0, next_report = 0;
  using Clock = std::chrono::steady_clock;
  const Clock::time_point wall0 = Clock::now();
  std::optional<Timestamp> data0;
  std::vector<double> image_call_ms;
  auto timed = [&out](auto&& call) {
    const Clock::time_point t = Clock::now();
    Status st = call();
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t).count();
    out.max_call_ms = std::max(out.max_call_ms, ms);
    return std::make_pair(st, ms);
  };
  Measurement m;
  while (reader.next(m)) {
    if (options.realtime) {
      // Live playback: a measurement is handed over when its time has come.
      const Timestamp t = stampOf(m);
      if (!data0) data0 = t;
      const auto due = wall0 + std::chrono::nanoseconds(static_cast<int64_t>(static_cast<double>(t - *data0) /
                                                                              realtime_speed));
      std::this_thread::sleep_until(due);
    }
    Status s;
    if (const auto* imu = std::get_if<ImuSample>(&m)) {
      ++out.imu_samples;
      s = timed([&] { return (*est)->addImu(*imu); }).first;
    } else if (const auto* ref = std::get_if<CameraFrameRef>(&m)) {
      // Only the cameras the estimator uses are decoded (PNG decoding is a large share of a run).
      if (ref->cam_id == options.master_camera) {
        ++out.images;
        auto img = reader.loadImage(*ref);
        if (img.ok()) {
          auto [st, ms] = timed([&] { return (*est)->addImage(*img); });
          s = st;
          image_call_ms.push_back(ms);
        } else {
          s = img.status();
        }
      }
    }
    if (!s.ok()) {
      ++out.input_errors;
      std::lock_guard<std::mutex> lk(events_mu);
      if (out.input_errors <= 20) out.events.push_back("input: " + s.message());
    }
    if (progress && ++done >= next_report) {
      progress(static_cast<double>(done) / static_cast<double>(total));
      next_report = done + total / 100 + 1;
    }
  }
  (*est)->flush();
  if (!image_call_ms.empty()) {
    std::nth_element(image_call_ms.begin(), image_call_ms.begin() + static_cast<long>(image_call_ms.size() / 2),
                     image_call_ms.end());
    out.median_image_call_ms = image_call_ms[image_call_ms.size() / 2];
  }
  out.dropped_keyframes = (*est)->droppedKeyframes();
  out.timings = (*est)->timings();
  out.resets = (*est)->resets();
  out.segments = (*est)->segments();
  out.final_status = (*est)->status();
  return out;
}

}  // namespace msvio
