// `msvio run`: the estimator on a dataset, offline (timestamp order, deterministic).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "app_config.h"
#include "commands.h"
#include "msvio/io/config.h"
#include "msvio/io/trajectory_io.h"
#include "msvio/io/tum_rgbd_reader.h"
#include "msvio/pipeline/dataset_runner.h"

namespace msvio::cli {
namespace {

struct RunArgs {
  std::string dataset;
  std::string config_file;
  std::string out_dir = "msvio_out";
  bool quiet = false;
  bool realtime = false;
  double speed = 1.0;
};

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

int runDatasetCommand(const std::string& dataset, const AppConfig& config, const std::string& out_dir, bool quiet,
                      DatasetRunResult* result_out, double realtime_speed) {
  auto reader = openDataset(dataset, config.dataset);
  if (!reader.ok()) {
    std::fprintf(stderr, "msvio run: %s\n", reader.status().message().c_str());
    return 2;
  }
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) {
    std::fprintf(stderr, "msvio run: cannot create '%s': %s\n", out_dir.c_str(), ec.message().c_str());
    return 1;
  }
  // The bar redraws one line with '\r': only on a terminal, not into logs or pipes.
  const bool show_bar = !quiet && isatty(fileno(stderr));
  auto progress = [show_bar](double f) {
    if (!show_bar) return;
    const int width = 40, filled = static_cast<int>(f * width);
    std::fprintf(stderr, "\r[%s%s] %3d %%", std::string(filled, '#').c_str(), std::string(width - filled, ' ').c_str(),
                 static_cast<int>(100 * f));
  };
  // The trajectories and covariances are written as they are produced (memory stays flat over
  // a long run); a file that cannot be opened fails the command before the run starts.
  const std::string kf_path = out_dir + "/trajectory_keyframes.tum";
  const std::string imu_path = out_dir + "/trajectory_imu.tum";
  const std::string cov_path = out_dir + "/covariance_keyframes.txt";
  auto kf_writer = io::TumTrajectoryWriter::open(kf_path, "msvio keyframe trajectory (T_world_body)");
  auto imu_writer = io::TumTrajectoryWriter::open(imu_path, "msvio IMU-rate trajectory (T_world_body)");
  auto cov_writer = io::CovarianceWriter::open(cov_path, "msvio latest-state covariance [dp, dtheta]");
  for (const Status& s : {kf_writer.status(), imu_writer.status(), cov_writer.status()}) {
    if (!s.ok()) {
      std::fprintf(stderr, "msvio run: %s\n", s.message().c_str());
      return 1;
    }
  }
  DatasetRunSinks sinks;
  sinks.keyframe = [&](const OdometryOutput& o) {
    kf_writer->write({o.t_ns, Pose(o.state.q, o.state.p)});
    if (o.covariance.rows() >= 6) cov_writer->write(o.t_ns, o.covariance.topLeftCorner<6, 6>());
  };
  sinks.imu_rate = [&](const OdometryOutput& o) { imu_writer->write({o.t_ns, Pose(o.state.q, o.state.p)}); };
  const auto t0 = std::chrono::steady_clock::now();
  auto run = runEstimatorOnDataset(*reader, config.estimator, progress, realtime_speed, sinks);
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (show_bar) std::fprintf(stderr, "\n");
  for (const Status& s : {kf_writer->close(), imu_writer->close(), cov_writer->close()}) {
    if (!s.ok()) {
      std::fprintf(stderr, "msvio run: %s\n", s.message().c_str());
      return 1;
    }
  }
  if (!run.ok()) {
    std::fprintf(stderr, "msvio run: %s\n", run.status().message().c_str());
    return 2;
  }
  std::ofstream timing(out_dir + "/timing.csv");
  timing << "#t [ns],frontend [ms],optimize [ms],marginalize [ms],total [ms],features,reprojection_rms [px],"
            "tracked\n";
  std::vector<double> fe, opt, marg, total;
  for (const auto& t : run->timings) {
    timing << t.t_ns << ',' << t.frontend_ms << ',' << t.optimize_ms << ',' << t.marginalize_ms << ',' << t.total_ms
           << ',' << t.features << ',' << t.reprojection_rms_px << ',' << t.tracked << '\n';
    fe.push_back(t.frontend_ms);
    opt.push_back(t.optimize_ms);
    marg.push_back(t.marginalize_ms);
    total.push_back(t.total_ms);
  }
  // Tracking segments: each (re-)initialization starts one; the gaps between them have no
  // odometry and each segment has its own level world frame (docs/pipeline.md).
  std::ofstream seg_file(out_dir + "/segments.csv");
  seg_file << "#segment,t_begin [ns],t_end [ns],t_reset [ns],keyframes,end_reason\n";
  nlohmann::json segments = nlohmann::json::array();
  for (const auto& sg : run->segments) {
    seg_file << sg.index << ',' << sg.t_begin_ns << ',' << sg.t_end_ns << ',' << sg.t_reset_ns << ',' << sg.keyframes
             << ",\""
             << sg.end_reason << "\"\n";
    segments.push_back({{"index", sg.index}, {"t_begin_s", toSec(sg.t_begin_ns)}, {"t_end_s", toSec(sg.t_end_ns)},
                        {"t_reset_s", toSec(sg.t_reset_ns)},
                        {"keyframes", sg.keyframes}, {"end_reason", sg.end_reason}});
  }
  const double duration_s =
      reader->imuSamples().empty() ? 0.0 : toSec(reader->imuSamples().back().t_ns - reader->imuSamples().front().t_ns);
  nlohmann::json summary = {
      {"dataset", dataset},
      {"images", run->images},
      {"imu_samples", run->imu_samples},
      {"keyframes_published", run->keyframes_published},
      {"imu_rate_poses", run->imu_rate_published},
      {"resets", run->resets},
      {"input_errors", run->input_errors},
      {"realtime", config.estimator.realtime},
      {"realtime_speed", config.estimator.realtime ? realtime_speed : 0.0},
      {"dropped_keyframes", run->dropped_keyframes},
      {"max_call_ms", run->max_call_ms},
      {"median_image_call_ms", run->median_image_call_ms},
      {"time_s", {{"image_decode_prefetch_thread", run->image_load_s},
                  {"add_image", run->image_calls_s},
                  {"add_imu", run->imu_calls_s},
                  {"wait_for_images", run->reader_wait_s},
                  {"final_flush", run->flush_s}}},
      {"thread_cpu_s", {{"caller", run->caller_cpu_s}, {"backend", run->backend_cpu_s},
                        {"prefetch", run->prefetch_cpu_s}}},
      {"final_status", toString(run->final_status)},
      {"dataset_duration_s", duration_s},
      {"wall_time_s", wall_s},
      {"real_time_factor", wall_s > 0 ? duration_s / wall_s : 0.0},
      {"median_ms", {{"frontend", median(fe)}, {"optimize", median(opt)}, {"marginalize", median(marg)},
                     {"total", median(total)}}},
      {"segments", segments},
      {"events", run->events},
      {"reader_warnings", reader->warnings().size()},
      {"imu_noise", run->imu_noise},
  };
  std::ofstream(out_dir + "/summary.json") << summary.dump(2) << '\n';
  if (!quiet) {
    std::printf("msvio run: %d images, %zu keyframe states, %d resets, %zu tracking segments, final status %s\n",
                run->images, run->keyframes_published, run->resets, run->segments.size(), toString(run->final_status));
    std::printf("  %.1f s of data in %.1f s (%.1fx real time); median per keyframe: front-end %.2f ms, "
                "optimize %.2f ms, marginalize %.2f ms\n",
                duration_s, wall_s, wall_s > 0 ? duration_s / wall_s : 0.0, median(fe), median(opt), median(marg));
    std::printf("  IMU noise: %s\n", run->imu_noise.c_str());
    for (const auto& e : run->events) std::printf("  event %s\n", e.c_str());
    std::printf("  wrote %s, %s, %s, %s/timing.csv, %s/segments.csv, %s/summary.json\n", kf_path.c_str(),
                imu_path.c_str(), cov_path.c_str(), out_dir.c_str(), out_dir.c_str(), out_dir.c_str());
  }
  if (result_out) *result_out = std::move(*run);
  return 0;
}

Command registerRunCommand(CLI::App& root) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* app = root.add_subcommand("run", "Run the estimator on a dataset (EuRoC/ASL or TUM RGB-D folder)");
  app->add_option("--dataset", args->dataset, "dataset folder (EuRoC/ASL mav0 or its parent, or TUM RGB-D)")
      ->required();
  app->add_option("--config", args->config_file, "YAML configuration overlaid on the defaults (msvio config --dump)");
  app->add_option("--out", args->out_dir, "output folder: trajectories (TUM), covariances, timing.csv, summary.json")
      ->capture_default_str();
  app->add_flag("--quiet", args->quiet, "no progress bar or summary on the terminal");
  app->add_flag("--realtime", args->realtime,
                "real-time mode: play the dataset back at its recorded rate, back-end on its own thread "
                "(= estimator.realtime: true; not deterministic)");
  CLI::Option* speed = app->add_option("--speed", args->speed,
                  "real-time mode: playback rate relative to the recording (2: twice as fast; implies --realtime)")
      ->check(CLI::Range(0.01, 100.0))
      ->capture_default_str();
  return {app, [args, speed]() {
            AppConfig config;
            if (!args->config_file.empty()) {
              if (Status s = loadOptionsFile(args->config_file, config); !s.ok()) {
                std::fprintf(stderr, "msvio run: %s\n", s.message().c_str());
                return 2;
              }
            }
            if (args->realtime || speed->count() > 0) config.estimator.realtime = true;
            return runDatasetCommand(args->dataset, config, args->out_dir, args->quiet, nullptr, args->speed);
          }};
}

}  // namespace msvio::cli
