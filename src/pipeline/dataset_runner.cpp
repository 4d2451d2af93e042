#include "msvio/pipeline/dataset_runner.h"

#include <fmt/format.h>

namespace msvio {

Result<DatasetRunResult> runEstimatorOnDataset(DatasetReader& reader, const EstimatorOptions& options,
                                               const std::function<void(double)>& progress) {
  auto est = Estimator::create(options, reader.cameras());
  if (!est.ok()) return est.status();
  DatasetRunResult out;
  (*est)->setKeyframeCallback([&out](const OdometryOutput& o) {
    out.keyframes.push_back({o.t_ns, Pose(o.state.q, o.state.p)});
    out.covariances.push_back(o.covariance);
    out.velocities.push_back(o.state.v);
  });
  (*est)->setImuRateCallback([&out](const OdometryOutput& o) { out.imu_rate.push_back({o.t_ns, Pose(o.state.q, o.state.p)}); });
  (*est)->setEventCallback([&out](Timestamp t, const std::string& e) {
    out.events.push_back(fmt::format("{:.3f}: {}", toSec(t), e));
  });
  const size_t total = std::max<size_t>(reader.size(), 1);
  size_t done = 0, next_report = 0;
  Measurement m;
  while (reader.next(m)) {
    Status s;
    if (const auto* imu = std::get_if<ImuSample>(&m)) {
      ++out.imu_samples;
      s = (*est)->addImu(*imu);
    } else if (const auto* ref = std::get_if<CameraFrameRef>(&m)) {
      // Only the cameras the estimator uses are decoded (PNG decoding is a large share of a run).
      if (ref->cam_id == options.master_camera) {
        ++out.images;
        auto img = reader.loadImage(*ref);
        s = img.ok() ? (*est)->addImage(*img) : img.status();
      }
    }
    if (!s.ok()) {
      ++out.input_errors;
      if (out.input_errors <= 20) out.events.push_back("input: " + s.message());
    }
    if (progress && ++done >= next_report) {
      progress(static_cast<double>(done) / static_cast<double>(total));
      next_report = done + total / 100 + 1;
    }
  }
  out.timings = (*est)->timings();
  out.resets = (*est)->resets();
  out.final_status = (*est)->status();
  return out;
}

}  // namespace msvio
