#include "msvio/sim/dataset.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>

#include <fmt/format.h>

#include "msvio/core/bounded_queue.h"
#include "msvio/core/logging.h"
#include "msvio/io/config.h"
#include "msvio/io/euroc_writer.h"
#include "msvio/io/sensor_yaml.h"
#include "msvio/io/trajectory_io.h"
#include "msvio/sim/random.h"
#include "msvio/sim/range_sim.h"
#include "msvio/sim/recorded_imu.h"

namespace msvio::sim {
namespace fs = std::filesystem;

namespace {

struct FrameEvent {
  Timestamp t_ns;  ///< trigger time since τ = 0 (IMU clock) [ns]
  int cam;
  int k;
};

struct Landmark {
  Eigen::Vector3d p;
};

/// Area-weighted uniform points on the scene's rectangles within `radius` of `centre`.
std::vector<Landmark> sampleLandmarks(const Scene& scene, int count, const Eigen::Vector3d& centre,
                                      double radius, uint64_t seed) {
  std::vector<Landmark> out;
  std::vector<double> cum;
  double total = 0;
  for (const Rect& r : scene.rects) {
    total += r.size_u * r.size_v;
    cum.push_back(total);
  }
  if (scene.rects.empty() || count <= 0) return out;
  Rng rng(mixSeed(seed ^ 0x1A4D3A4CULL));
  const long long max_tries = 400LL * count;
  for (long long tries = 0; tries < max_tries && static_cast<int>(out.size()) < count; ++tries) {
    const double a = rng.uniform(0, total);
    const size_t i = std::min(scene.rects.size() - 1,
                              static_cast<size_t>(std::lower_bound(cum.begin(), cum.end(), a) - cum.begin()));
    const Rect& r = scene.rects[i];
    // Keep a small margin from edges so points are not ambiguous between two faces.
    const double mu = std::min(0.01, 0.1 * r.size_u), mv = std::min(0.01, 0.1 * r.size_v);
    const Eigen::Vector3d p = r.origin + rng.uniform(mu, r.size_u - mu) * r.e_u + rng.uniform(mv, r.size_v - mv) * r.e_v;
    if ((p - centre).norm() > radius) continue;
    out.push_back({p});
  }
  return out;
}

/// Encodes and writes the PNGs on a second thread while the next frame renders (PNG encoding
/// through EurocWriter costs about as much as rendering). One consumer in FIFO order, so the
/// files and the data.csv rows are exactly those of writing inline; the queue is the project's
/// one bounded queue (core/bounded_queue.h), blocking when full.
class AsyncImageWriter {
 public:
  /// `threaded` = false writes inline in push() (the reference behaviour).
  AsyncImageWriter(EurocWriter* w, bool threaded) : w_(w) {
    if (threaded) thread_ = std::thread([this] { run(); });
  }
  ~AsyncImageWriter() { (void)finish(); }
  AsyncImageWriter(const AsyncImageWriter&) = delete;
  AsyncImageWriter& operator=(const AsyncImageWriter&) = delete;

  /// Queues an image (depth = false: camera `index`, else depth camera `index`); pass it moved
  /// (the writer thread then owns the buffer alone). Returns the first write error so far.
  Status push(bool depth, int index, Timestamp stamp, cv::Mat img) {
    if (!thread_.joinable()) return depth ? w_->writeDepth(index, stamp, img) : w_->writeImage(index, stamp, img);
    if (Status s = status(); !s.ok()) return s;
    jobs_.push({depth, index, stamp, std::move(img)});  // after a write error: closed, discarded
    return status();
  }
  /// Writes what is queued, stops the thread; returns the first write error.
  Status finish() {
    if (thread_.joinable()) {
      jobs_.waitIdle();  // returns at once after a write error (the queue is closed)
      jobs_.close();
      thread_.join();
    }
    return status();
  }

 private:
  struct Job {
    bool depth;
    int index;
    Timestamp stamp;
    cv::Mat img;
  };
  static constexpr size_t kMaxQueued = 4;

  Status status() {
    std::lock_guard<std::mutex> lock(status_mu_);
    return status_;
  }

  void run() {
    while (std::optional<Job> job = jobs_.pop()) {
      const Status s = job->depth ? w_->writeDepth(job->index, job->stamp, job->img)
                                  : w_->writeImage(job->index, job->stamp, job->img);
      if (!s.ok()) {
        {
          std::lock_guard<std::mutex> lock(status_mu_);
          status_ = s;
        }
        jobs_.close();  // wakes a blocked push() and finish(); later pushes are discarded
        return;
      }
      jobs_.done();
    }
  }

  EurocWriter* w_;
  BoundedQueue<Job> jobs_{kMaxQueued};
  std::mutex status_mu_;
  Status status_ = Status::Ok();
  std::thread thread_;  ///< last member: started after the others exist
};


/// The recorded IMU of `o.imu.recorded` over [0, dur_ns] on the trajectory's clock, with the
/// ground truth at its stamps (biases from an EuRoC state trajectory file, else zero).
Result<std::vector<ImuSimSample>> recordedImu(const ScenarioOptions& o, const SimTrajectory& traj, Timestamp dur_ns,
                                              double* rate_hz) {
  auto all = readImuCsv(o.imu.recorded);
  if (!all.ok()) return all.status();
  // τ = 0 is the recorded trajectory's first stamp (recordedTrajectory() in scenario.cpp), else
  // the IMU file's first stamp.
  Timestamp t_ref = all->front().t_ns;
  RecordedBiases biases;
  if (o.trajectory.type == "recorded") {
    auto gt = io::readGroundTruth(o.trajectory.file);
    if (!gt.ok()) return gt.status();
    if (gt->poses.empty()) return Status::Errorf("trajectory file '{}' has no poses", o.trajectory.file);
    t_ref = gt->poses.front().t_ns;
    biases = readEurocStateBiases(o.trajectory.file);
  }
  auto window = recordedImuWindow(*all, t_ref, dur_ns, o.imu.recorded, rate_hz);
  if (!window.ok()) return window.status();
  std::vector<ImuSimSample> out;
  out.reserve(window->size());
  for (const ImuSample& m : *window) {
    ImuSimSample s;
    s.meas = m;
    s.truth = traj.evaluate(toSec(m.t_ns));
    biases.at(m.t_ns + t_ref, &s.gyro_bias, &s.acc_bias);
    out.push_back(s);
  }
  return out;
}

}  // namespace

void depthSensorModel(const cv::Mat& depth_m, const DepthSpec& spec, uint64_t seed, cv::Mat* depth16) {
  depth16->create(depth_m.rows, depth_m.cols, CV_16UC1);
  Rng rng(mixSeed(seed ^ 0xDE9703ULL));
  const float thr = static_cast<float>(spec.edge_threshold);
  for (int y = 0; y < depth_m.rows; ++y) {
    const float* row = depth_m.ptr<float>(y);
    uint16_t* out = depth16->ptr<uint16_t>(y);
    for (int x = 0; x < depth_m.cols; ++x) {
      const float z = row[x];
      // Draw the random numbers for every pixel so that the sequence does not depend on content.
      const double u = rng.uniform();
      const double n = rng.normal();
      bool valid = z > spec.min_range && z < spec.max_range && u >= spec.hole_fraction;
      if (valid) {
        // Flying pixels at depth discontinuities have no return (as with stereo/ToF sensors).
        const float zl = x > 0 ? row[x - 1] : z, zr = x + 1 < depth_m.cols ? row[x + 1] : z;
        const float zu = y > 0 ? depth_m.ptr<float>(y - 1)[x] : z;
        const float zd = y + 1 < depth_m.rows ? depth_m.ptr<float>(y + 1)[x] : z;
        const float jump = std::max({std::fabs(zl - z), std::fabs(zr - z), std::fabs(zu - z), std::fabs(zd - z)});
        valid = jump < thr * z;
      }
      if (!valid) {
        out[x] = 0;
        continue;
      }
      const double zn = z + spec.noise_coeff * z * z * n;
      const long q = std::lround(zn / spec.scale_m);
      out[x] = static_cast<uint16_t>(std::clamp(q, 1L, 65535L));
    }
  }
}

Result<SimDatasetStats> writeSimDataset(const Scenario& sc, const std::string& out_dir, bool async_write) {
  auto log = getLogger("sim");
  const ScenarioOptions& o = sc.opts;
  const uint64_t seed = static_cast<uint64_t>(o.seed);
  auto traj_r = buildTrajectory(o.trajectory, o.duration_s);
  if (!traj_r.ok()) return traj_r.status().withContext(sc.source + ": trajectory");
  const SimTrajectory& traj = **traj_r;
  const double duration = std::min(o.duration_s, traj.endTime() - traj.startTime());
  const Timestamp dur_ns = fromSec(duration);
  auto scene_r = buildScene(o.scene, seed);
  if (!scene_r.ok()) return scene_r.status().withContext(sc.source + ": scene");
  const Scene& scene = *scene_r;
  auto writer_r = EurocWriter::create(out_dir, o.png_compression);
  if (!writer_r.ok()) return writer_r.status();
  EurocWriter& w = *writer_r;
  SimDatasetStats stats;
  stats.duration_s = duration;
  const Timestamp origin = o.time_origin_ns;

  // IMU and ground truth (body frame, IMU rate): simulated, or copied from a recording.
  std::vector<ImuSimSample> imu;
  ImuCalibration imu_calib = o.imu.calibration();
  if (o.imu.recorded.empty()) {
    imu = simulateImu(traj, o.imu, 0, dur_ns, seed);
  } else {
    auto rec = recordedImu(o, traj, dur_ns, &imu_calib.rate_hz);
    if (!rec.ok()) return rec.status().withContext(sc.source + ": imu.recorded");
    imu = std::move(rec).value();
  }
  if (Status s = w.setImu(imu_calib); !s.ok()) return s;
  if (o.imu.recorded.empty()) {
    // The simulated noise values next to the stated ones (a recorded IMU's truth is unknown).
    const fs::path truth_yaml = fs::path(out_dir) / "mav0" / imu_calib.name / "sensor_truth.yaml";
    if (Status s = writeImuSensorYaml(truth_yaml.string(), o.imu.trueCalibration()); !s.ok()) return s;
  }
  Trajectory tum;
  tum.reserve(imu.size());
  for (const ImuSimSample& s : imu) {
    ImuSample m = s.meas;
    m.t_ns += origin;
    if (Status st = w.writeImu(m); !st.ok()) return st;
    GroundTruthState g{m.t_ns, s.truth.T_wb, s.truth.v_w, s.gyro_bias, s.acc_bias};
    if (Status st = w.writeGroundTruth(g); !st.ok()) return st;
    tum.push_back({m.t_ns, s.truth.T_wb});
  }
  stats.imu_samples = static_cast<int>(imu.size());
  if (Status s = io::writeTumTrajectory((fs::path(out_dir) / "groundtruth.tum").string(), tum,
                                        "msvio sim ground truth: body pose T_wb, t [s] x y z qx qy qz qw");
      !s.ok()) {
    return s;
  }

  // Cameras, depth cameras, renderers.
  std::vector<CameraCalibration> calibs;
  std::vector<CameraRenderer> renderers;
  std::vector<int> depth_of_cam(sc.cameras.size(), -1);
  for (size_t i = 0; i < sc.cameras.size(); ++i) {
    auto c = sc.cameras[i].calibration(static_cast<int>(i));
    if (!c.ok()) return c.status();
    auto r = CameraRenderer::create(*c, sc.cameras[i].render);
    if (!r.ok()) return r.status().withContext(fmt::format("{}: cameras[{}].render", sc.source, i));
    // sensor.yaml gets the nominal calibration, sensor_truth.yaml the true one that renders.
    auto nominal = sc.cameras[i].nominalCalibration(static_cast<int>(i), seed);
    if (!nominal.ok()) return nominal.status();
    auto idx = w.addCamera(*nominal);
    if (!idx.ok()) return idx.status();
    const fs::path truth_yaml = fs::path(out_dir) / "mav0" / c->name / "sensor_truth.yaml";
    if (Status s = writeCameraSensorYaml(truth_yaml.string(), *c); !s.ok()) return s;
    calibs.push_back(*c);
    renderers.push_back(std::move(r).value());
  }
  for (size_t d = 0; d < sc.depth.size(); ++d) {
    DepthCalibration dc;
    dc.name = "depth" + std::to_string(d);
    dc.camera_index = sc.depth[d].camera;
    dc.scale_m = sc.depth[d].scale_m;
    dc.min_range_m = sc.depth[d].min_range;
    dc.max_range_m = sc.depth[d].max_range;
    auto idx = w.addDepth(dc);
    if (!idx.ok()) return idx.status();
    depth_of_cam[static_cast<size_t>(sc.depth[d].camera)] = static_cast<int>(d);
  }
  std::vector<FrameEvent> events;
  for (size_t i = 0; i < sc.cameras.size(); ++i) {
    const Timestamp phase = fromSec(sc.cameras[i].phase_s);
    for (int k = 0;; ++k) {
      const Timestamp t = phase + static_cast<Timestamp>(std::llround(k * 1e9 / sc.cameras[i].rate_hz));
      if (t > dur_ns) break;
      events.push_back({t, static_cast<int>(i), k});
    }
  }
  std::sort(events.begin(), events.end(), [](const FrameEvent& a, const FrameEvent& b) {
    return a.t_ns != b.t_ns ? a.t_ns < b.t_ns : a.cam < b.cam;
  });
  stats.frames.assign(sc.cameras.size(), 0);

  // Landmarks.
  std::vector<Landmark> landmarks;
  std::ofstream obs;
  if (o.landmarks.enabled) {
    landmarks = sampleLandmarks(scene, o.landmarks.count, traj.evaluate(0.0).T_wb.p, o.landmarks.max_range, seed);
    std::ofstream lf(fs::path(out_dir) / "landmarks.csv", std::ios::binary);
    lf << "#id,x [m],y [m],z [m]\n";
    for (size_t i = 0; i < landmarks.size(); ++i) {
      lf << fmt::format("{},{},{},{}\n", i, landmarks[i].p.x(), landmarks[i].p.y(), landmarks[i].p.z());
    }
    if (!lf) return Status::Errorf("cannot write '{}'", (fs::path(out_dir) / "landmarks.csv").string());
    obs.open(fs::path(out_dir) / "observations.csv", std::ios::binary);
    obs << "#timestamp [ns],cam_id,landmark_id,u [px],v [px],depth [m]\n";
    stats.landmarks = static_cast<int>(landmarks.size());
  }

  cv::Mat depth;
  std::vector<Pose> sub_poses;
  size_t done = 0;
  AsyncImageWriter image_writer(&w, async_write);
  for (const FrameEvent& e : events) {
    cv::Mat image, depth16;  // fresh buffers: the previous ones may still be being encoded
    const CameraSpec& cs = sc.cameras[static_cast<size_t>(e.cam)];
    CameraRenderer& r = renderers[static_cast<size_t>(e.cam)];
    const CameraCalibration& calib = calibs[static_cast<size_t>(e.cam)];
    const double t = toSec(e.t_ns);
    sub_poses.clear();
    for (double ts : r.subframeTimes(t)) sub_poses.push_back(traj.evaluate(ts).T_wb * calib.T_bc);
    const uint64_t frame_seed = mixSeed(seed * 1000003ULL + static_cast<uint64_t>(e.cam) * 7919ULL +
                                        (static_cast<uint64_t>(e.k) << 20));
    const int di = depth_of_cam[static_cast<size_t>(e.cam)];
    r.render(scene, sub_poses, cs.render.gainAt(t), frame_seed, &image, di >= 0 ? &depth : nullptr);
    const Timestamp stamp = origin + e.t_ns - calib.time_offset_ns;
    // Moved, not shared: the writer thread holds the only reference, so the buffer is freed on
    // the thread that encodes it. (Sharing it is correct too — cv::Mat's reference count is
    // atomic — but the count is dropped inside libopencv_core, where ThreadSanitizer cannot see
    // it, and it reports the free as a race with the encoder's read.)
    if (Status s = image_writer.push(false, e.cam, stamp, std::move(image)); !s.ok()) return s;
    ++stats.frames[static_cast<size_t>(e.cam)];
    if (di >= 0) {
      depthSensorModel(depth, sc.depth[static_cast<size_t>(di)], frame_seed, &depth16);
      if (Status s = image_writer.push(true, di, stamp, std::move(depth16)); !s.ok()) return s;
      ++stats.depth_frames;
    }
    if (!landmarks.empty()) {
      const Pose T_wc = traj.evaluate(t).T_wb * calib.T_bc;
      const Pose T_cw = T_wc.inverse();
      for (size_t i = 0; i < landmarks.size(); ++i) {
        const Eigen::Vector3d X_c = T_cw * landmarks[i].p;
        if (X_c.z() < 0.05 || X_c.norm() > o.landmarks.max_range) continue;
        const auto uv = r.camera().project(X_c);
        if (!uv || !r.camera().inImage(*uv)) continue;
        if (!r.visible(static_cast<int>(std::lround(uv->x())), static_cast<int>(std::lround(uv->y())))) continue;
        const double dist = X_c.norm();
        const auto hit = scene.castRay(T_wc.p, (landmarks[i].p - T_wc.p) / dist);
        if (hit && hit->range < dist * (1.0 - 1e-6) - 1e-4) continue;  // occluded
        obs << fmt::format("{},{},{},{},{},{}\n", stamp, e.cam, i, uv->x(), uv->y(), X_c.z());
        ++stats.observations;
      }
    }
    ++done;
    if (events.size() >= 10 && done % (events.size() / 10) == 0) {
      log->info("sim: {}/{} frames ({:.0f} %)", done, events.size(), 100.0 * done / events.size());
    }
  }

  if (Status s = image_writer.finish(); !s.ok()) return s;

  // Rangefinder (IMU clock).
  if (o.rangefinder.enabled) {
    RangeCalibration rc;
    rc.T_br = Pose(Eigen::Quaterniond(rangefinderRotation()), o.rangefinder.p_br);
    rc.max_range_m = o.rangefinder.max_range;
    rc.noise_std_m = o.rangefinder.noise_std;
    if (Status s = w.setRange(rc); !s.ok()) return s;
    // The ray cast with noise, drop-outs and spurious returns (sim/range_sim.h).
    for (const RangeSample& r : simulateRange(scene, traj, o.rangefinder, dur_ns, seed)) {
      if (Status s = w.writeRange({origin + r.t_ns, r.range_m}); !s.ok()) return s;
      ++stats.range_samples;
    }
  }
  if (obs.is_open()) {
    obs.close();
    if (!obs) return Status::Errorf("cannot write '{}'", (fs::path(out_dir) / "observations.csv").string());
  }
  {
    std::ofstream f(fs::path(out_dir) / "scenario.yaml", std::ios::binary);
    f << "# Effective options of scenario '" << o.name << "' (msvio sim; cameras/depth lists not repeated: see "
      << sc.source << ")\n"
      << dumpOptions(o);
  }
  if (Status s = w.close(); !s.ok()) return s;
  return stats;
}

}  // namespace msvio::sim
