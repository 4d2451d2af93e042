// `msvio run`: the estimator on a dataset, offline (timestamp order, deterministic).
#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "interrupt.h"
#include "msvio/core/so3.h"
#include "msvio/io/rig_io.h"
#include "msvio/io/trajectory_io.h"
#include "msvio/io/tum_rgbd_reader.h"
#include "msvio/pipeline/app_config.h"
#include "msvio/pipeline/dataset_runner.h"
#include "msvio/pipeline/run_outputs.h"

namespace msvio::cli {
namespace {

struct RunArgs {
  std::string dataset;
  std::string config_file;
  std::string reference;
  std::string kalibr_camchain, kalibr_imu;
  std::string out_dir = "msvio_out";
  bool quiet = false;
  bool realtime = false;
  bool force = false;
  bool selection_features = false;
  double speed = 1.0;
};

const char* const kKeyframesFile = "trajectory_keyframes.tum";
const char* const kImuFile = "trajectory_imu.tum";
const char* const kCovarianceFile = "covariance_keyframes.txt";
const char* const kStatesFile = "states.csv";
const char* const kCalibrationFile = "calibration.csv";  // only while the calibration is estimated online
const char* const kOdometryFile = "odometry.csv";        // with the auxiliary estimator only
const char* const kSelectionFile = "selection.csv";      // with window.selection.record_features only

/// states.csv row of a keyframe output: σ from the covariance of [δp, δθ, δv, δb_a, δb_ω]
/// (OdometryOutput), written in the file's [p, θ, v, b_ω, b_a] order.
io::StampedState stampedState(const OdometryOutput& o) {
  io::StampedState s;
  s.t_ns = o.t_ns;
  s.pose = Pose(o.state.q, o.state.p);
  s.v = o.state.v;
  s.b_w = o.state.b_w;
  s.b_a = o.state.b_a;
  if (o.covariance.rows() >= 15) {
    const Eigen::VectorXd sd = o.covariance.diagonal().head<15>().cwiseMax(0.0).cwiseSqrt();
    s.sigma << sd.segment<9>(0), sd.segment<3>(12), sd.segment<3>(9);
  }
  return s;
}

const char* signalName(int sig) { return sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "a signal"; }

/// A dataset without IMU samples or without images of the master camera gives no state at all:
/// said before anything is written, naming the stream's file.
Status checkStreams(const DatasetReader& reader, int master) {
  const std::vector<StreamSummary> streams = reader.streams();
  if (reader.imuSamples().empty()) {
    for (const auto& s : streams) {
      if (reader.imu() && s.name == reader.imu()->name) {
        return Status::Errorf("{}: no IMU samples ({} data rows read): the estimator needs the IMU", s.file,
                              s.rows_read);
      }
    }
    return Status::Errorf("{}: the dataset has no IMU stream: the estimator needs the IMU", reader.root());
  }
  if (master >= static_cast<int>(reader.cameras().size())) return Status::Ok();  // Estimator::create says why
  if (reader.imageTimes(master).empty()) {
    const std::string& name = reader.cameras()[master].name;
    for (const auto& s : streams) {
      if (s.name == name) return Status::Errorf("{}: no images ({} data rows read)", s.file, s.rows_read);
    }
    return Status::Errorf("{}: camera {} has no images", reader.root(), name);
  }
  return Status::Ok();
}

/// The streamed outputs (timing.csv too: nothing per keyframe is kept in memory). Each file is
/// flushed at keyframe rate (and every 32 IMU-rate poses), so that what is on disk is always a
/// valid prefix — header first, whole lines — even if the process dies; between two flushes less
/// than a stream buffer accumulates.
struct StreamedOutputs {
  std::optional<io::TumTrajectoryWriter> keyframes, imu;
  std::optional<io::CovarianceWriter> covariance;
  std::optional<io::StateWriter> states;
  std::optional<TimingCsvWriter> timing;
  std::optional<io::CalibrationWriter> calibration;  // with window.calibration estimating anything
  std::vector<std::string> camera_names;
  std::optional<OdometryCsvWriter> odometry;  // the final stream, with the auxiliary estimator
  std::optional<SelectionCsvWriter> selection;  // selected vs ignored features, when recorded
  int imu_unflushed = 0;

  /// with_calibration: also calibration.csv (the online calibration per keyframe), rows named
  /// after `cameras`; aux: also odometry.csv (the final stream); with_selection: also selection.csv.
  Status open(const OutputFolder& folder, bool with_calibration, const std::vector<CameraCalibration>& cameras,
              bool aux, bool with_selection) {
    if (with_selection) {
      auto sw = SelectionCsvWriter::open(folder.file(kSelectionFile));
      if (!sw.ok()) return sw.status();
      selection.emplace(std::move(*sw));
      selection->flush();
    }
    if (with_calibration) {
      auto cw = io::CalibrationWriter::open(folder.file(kCalibrationFile));
      if (!cw.ok()) return cw.status();
      calibration.emplace(std::move(*cw));
      calibration->flush();
      for (const CameraCalibration& c : cameras) camera_names.push_back(c.name);
    }
    if (aux) {
      auto od = OdometryCsvWriter::open(folder.file(kOdometryFile));
      if (!od.ok()) return od.status();
      odometry.emplace(std::move(*od));
    }
    auto kf = io::TumTrajectoryWriter::open(folder.file(kKeyframesFile), "msvio keyframe trajectory (T_world_body)");
    auto im = io::TumTrajectoryWriter::open(folder.file(kImuFile), "msvio IMU-rate trajectory (T_world_body)");
    auto cov = io::CovarianceWriter::open(folder.file(kCovarianceFile), "msvio latest-state covariance [dp, dtheta]");
    auto st = io::StateWriter::open(folder.file(kStatesFile));
    auto tm = TimingCsvWriter::open(folder.file("timing.csv"));
    for (const Status& s : {kf.status(), im.status(), cov.status(), st.status(), tm.status()}) {
      if (!s.ok()) return s;
    }
    keyframes.emplace(std::move(*kf));
    imu.emplace(std::move(*im));
    covariance.emplace(std::move(*cov));
    states.emplace(std::move(*st));
    timing.emplace(std::move(*tm));
    keyframes->flush();
    imu->flush();
    covariance->flush();
    states->flush();
    timing->flush();
    return Status::Ok();
  }

  DatasetRunSinks sinks() {
    DatasetRunSinks s;
    s.keyframe = [this](const OdometryOutput& o) {
      keyframes->write({o.t_ns, Pose(o.state.q, o.state.p)});
      if (o.covariance.rows() >= 6) covariance->write(o.t_ns, o.covariance.topLeftCorner<6, 6>());
      states->write(stampedState(o));
      if (calibration && o.calibration) {
        const CalibrationOutput& c = *o.calibration;
        for (size_t k = 0; k < c.cameras.size(); ++k) {
          calibration->write(o.t_ns, k < camera_names.size() ? camera_names[k] : fmt::format("cam{}", k),
                             c.cameras[k], c.acc_scale, c.acc_scale_sigma, c.imu_intrinsics);
        }
        calibration->flush();
      }
      keyframes->flush();
      covariance->flush();
      states->flush();
    };
    s.timing = [this](const KeyframeTiming& t) {
      timing->write(t);
      timing->flush();
      if (selection) {
        selection->write(t);
        selection->flush();
      }
    };
    s.imu_rate = [this](const OdometryOutput& o) {
      imu->write({o.t_ns, Pose(o.state.q, o.state.p)});
      if (odometry) odometry->write(o);
      if (++imu_unflushed >= 32) {
        if (odometry) odometry->flush();
        imu->flush();
        imu_unflushed = 0;
      }
    };
    return s;
  }

  Status close() {
    Status first;
    for (Status s : {keyframes->close(), imu->close(), covariance->close(), states->close(), timing->close(),
                     calibration ? calibration->close() : Status::Ok()}) {
      if (first.ok() && !s.ok()) first = s;
    }
    if (odometry) {
      if (Status s = odometry->close(); first.ok() && !s.ok()) first = s;
    }
    if (selection) {
      if (Status s = selection->close(); first.ok() && !s.ok()) first = s;
    }
    return first;
  }
};

// summary.json's "imu_intrinsics": how they were estimated, L_a and L_ω in use (nested rows) and
// σ of l_a, l_ω (B.50-B.51; 0 where not estimated).
nlohmann::json imuIntrinsicsJson(const OnlineCalibrationOptions& oc, const ImuIntrinsicsEstimate& e) {
  auto rows = [](const Eigen::Matrix3d& L) {
    nlohmann::json m = nlohmann::json::array();
    for (int r = 0; r < 3; ++r) m.push_back({L(r, 0), L(r, 1), L(r, 2)});
    return m;
  };
  auto values = [](const auto& v) { return std::vector<double>(v.data(), v.data() + v.size()); };
  return {{"estimation", enumName(oc.imu_intrinsics)},
          {"L_a", rows(e.L_a)},
          {"L_w", rows(e.L_w)},
          {"sigma_l_a", values(e.sigma.head<kAccIntrinsicsDim>())},
          {"sigma_l_w", values(e.sigma.tail<kGyroIntrinsicsDim>())}};
}

nlohmann::json summaryJson(const std::string& dataset, const AppConfig& config, const DatasetReader& reader,
                           const Rig& rig, const std::string& calibration_source, const DatasetRunResult& run,
                           double realtime_speed, double wall_s, int signal) {
  const KeyframeTimingStats& ts = run.timing_stats;
  nlohmann::json segments = nlohmann::json::array();
  for (const auto& sg : run.segments) {
    segments.push_back({{"index", sg.index}, {"t_begin_s", toSec(sg.t_begin_ns)}, {"t_end_s", toSec(sg.t_end_ns)},
                        {"t_reset_s", toSec(sg.t_reset_ns)},
                        {"keyframes", sg.keyframes}, {"end_reason", sg.end_reason}});
  }
  const double duration_s =
      reader.imuSamples().empty() ? 0.0 : toSec(reader.imuSamples().back().t_ns - reader.imuSamples().front().t_ns);
  nlohmann::json summary = {
      {"dataset", dataset},
      {"images", run.images},
      {"imu_samples", run.imu_samples},
      {"keyframes_published", run.keyframes_published},
      {"imu_rate_poses", run.imu_rate_published},
      {"resets", run.resets},
      {"input_errors", run.input_errors},
      {"images_after_imu_end", run.images_after_imu_end},
      {"interrupted", run.interrupted},
      {"realtime", config.estimator.realtime},
      {"realtime_speed", config.estimator.realtime ? realtime_speed : 0.0},
      {"dropped_keyframes", run.dropped_keyframes},
      {"pseudo_keyframes_not_derotated", run.pseudo_keyframes_not_derotated},
      {"max_call_ms", run.max_call_ms},
      {"median_image_call_ms", run.median_image_call_ms},
      {"time_s",
       {{"image_decode_prefetch_thread", run.image_load_s},
        {"add_image", run.image_calls_s},
        {"add_imu", run.imu_calls_s},
        {"wait_for_images", run.reader_wait_s},
        {"wait_for_backend", run.backend_wait_s},
        {"final_flush", run.flush_s}}},
      {"thread_cpu_s",
       {{"caller", run.caller_cpu_s}, {"backend", run.backend_cpu_s}, {"prefetch", run.prefetch_cpu_s}}},
      {"final_status", toString(run.final_status)},
      {"dataset_duration_s", duration_s},
      {"wall_time_s", wall_s},
      {"real_time_factor", wall_s > 0 ? duration_s / wall_s : 0.0},
      {"median_ms",
       {{"frontend", ts.frontend_ms.median()},
        {"optimize", ts.optimize_ms.median()},
        {"marginalize", ts.marginalize_ms.median()},
        {"total", ts.total_ms.median()},
        {"stereo", ts.stereo_ms.median()}}},
      {"segments", segments},
      {"events", run.events},
      {"reader_warnings", reader.warnings().size()},
      {"imu_noise", run.imu_noise},
  };
  // Camera calibration used at the end (online estimate when window.calibration estimates it),
  // body frame, with its change from the calibration the run was given (sensor.yaml or Kalibr).
  const OnlineCalibrationOptions& oc = config.estimator.window.calibration;
  nlohmann::json calibration = nlohmann::json::array();
  for (size_t k = 0; k < run.calibration.size() && k < rig.cameras.size(); ++k) {
    const CameraCalibrationEstimate& c = run.calibration[k];
    const CameraCalibration& nominal = rig.cameras[k];
    const Eigen::Quaterniond q = c.T_ic.q.normalized();
    calibration.push_back(
        {{"camera", nominal.name},
         {"estimated_extrinsic", oc.estimate_extrinsics},
         {"estimated_time_offset", oc.estimate_time_offset},
         {"p_bc_m", {c.T_ic.p.x(), c.T_ic.p.y(), c.T_ic.p.z()}},
         {"q_bc_xyzw", {q.x(), q.y(), q.z(), q.w()}},
         {"time_offset_s", c.time_offset_s},
         {"change_rotation_deg", logQuat(nominal.T_bc.q.conjugate() * q).norm() * 180.0 / M_PI},
         {"change_translation_m", (c.T_ic.p - nominal.T_bc.p).norm()},
         {"change_time_offset_ms", 1e3 * (c.time_offset_s - toSec(nominal.time_offset_ns))},
         // σ of the last optimization (0 where not estimated): δp in the IMU frame, δθ about
         // the camera's axes (CameraCalibrationEstimate::sigma).
         {"sigma_p_m", {c.sigma(0), c.sigma(1), c.sigma(2)}},
         {"sigma_theta_deg", {c.sigma(3) * 180.0 / M_PI, c.sigma(4) * 180.0 / M_PI, c.sigma(5) * 180.0 / M_PI}},
         {"sigma_time_offset_ms", 1e3 * c.sigma(6)}});
  }
  summary["calibration"] = calibration;
  summary["calibration_source"] = calibration_source;
  summary["imu_acc_scale"] = {{"estimated", oc.estimatesAccScale()},
                              {"correction", {run.acc_scale.x(), run.acc_scale.y(), run.acc_scale.z()}}};
  summary["imu_intrinsics"] = imuIntrinsicsJson(oc, run.imu_intrinsics);
  if (run.range_samples_ignored > 0) summary["range_samples_ignored"] = run.range_samples_ignored;
  if (run.depth_frames > 0) {
    // Depth frames: given to their camera's images for the depth-aided velocity (7.5), or ignored.
    summary["depth_frames"] = {{"frames", run.depth_frames},
                               {"used", run.depth_frames_used},
                               {"ignored", run.depth_frames_ignored},
                               {"images_without_depth", run.depth_images_without_depth},
                               {"features_with_depth", run.depth_lookup.with_depth},
                               {"features_no_return", run.depth_lookup.no_return},
                               {"features_on_edges", run.depth_lookup.edge}};
  }
  if (run.aux) {
    // The auxiliary estimator and the state machine (docs/aux.md); their transitions are events.
    summary["aux"] = {{"range_samples", run.range_samples},
                      {"source_switches", run.switch_stats.switches},
                      {"max_switch_position_step_m", run.switch_stats.max_position_step_m},
                      {"max_switch_yaw_step_deg", run.switch_stats.max_yaw_step_rad * 180.0 / M_PI},
                      {"final_stream", std::string(kImuFile) + ", " + kOdometryFile}};
    if (run.aux_stats && run.depth_frames_used > 0) {
      const AuxStats& a = *run.aux_stats;
      summary["aux"]["depth_velocity"] = {{"accepted", a.depth_accepted},
                                          {"too_few_features", a.depth_too_few},
                                          {"too_few_inliers", a.depth_too_few_inliers},
                                          {"gated", a.depth_gated}};
    }
  }
  if (run.interrupted) summary["interrupted_by"] = signalName(signal);
  if (!run.stream_failure.empty()) summary["stream_failure"] = run.stream_failure;
  return summary;
}

/// What a run that finished needs to tell on stderr (also with --quiet): problems with the input
/// and runs that estimated nothing. Returns the exit code.
int reportProblems(const DatasetReader& reader, const DatasetRunResult& run, const std::string& out_dir, int signal) {
  for (const auto& e : run.events) {
    if (run.images_after_imu_end > 0 && e.find("input: the IMU stream ends at") == 0) {
      std::fprintf(stderr, "msvio run: warning: %s\n", e.c_str() + 7);
    }
  }
  if (run.input_errors > 0) {
    std::fprintf(stderr, "msvio run: warning: %d measurement(s) rejected (listed in %s/summary.json, 'events')",
                 run.input_errors, out_dir.c_str());
    // The rejections are the "input: " events that are not the reader's warnings (those were
    // logged when it opened the dataset) nor the IMU-end notice above.
    auto fromReader = [&](const std::string& e) {
      if (e.rfind("input: the IMU stream ends at", 0) == 0 || e.rfind("input: ... ", 0) == 0) return true;
      return std::any_of(reader.warnings().begin(), reader.warnings().end(),
                         [&](const DatasetWarning& w) { return e.compare(7, std::string::npos, w.message) == 0; });
    };
    int listed = 0;
    for (const auto& e : run.events) {
      if (listed >= 3 || e.rfind("input: ", 0) != 0 || fromReader(e)) continue;
      std::fprintf(stderr, "%s %s", listed++ == 0 ? ", the first:\n " : "\n ", e.c_str() + 7);
    }
    std::fprintf(stderr, "\n");
  }
  if (run.interrupted) {
    std::fprintf(stderr, "msvio run: interrupted by %s: the outputs in %s cover the data up to there\n",
                 signalName(signal), out_dir.c_str());
    return InterruptGuard::exitCode(signal);
  }
  if (!run.stream_failure.empty()) {
    std::fprintf(stderr, "msvio run: error: %s; the outputs in %s cover the data before it\n",
                 run.stream_failure.c_str(), out_dir.c_str());
    return 1;
  }
  if (run.keyframes_published == 0 && run.aux && run.imu_rate_published > 0) {
    // The final stream has rows (the range-less rest mode's held pose) though the primary
    // estimated nothing: not an error, but said.
    std::fprintf(stderr,
                 "msvio run: warning: the primary estimator estimated no state (final status '%s'%s); the final "
                 "stream (%s/%s) holds %zu rows of the auxiliary odometry only\n",
                 toString(run.final_status),
                 run.final_status == EstimatorStatus::kWaitingForMotion ? ", the data shows too little motion" : "",
                 out_dir.c_str(), kOdometryFile, run.imu_rate_published);
    return 0;
  }
  if (run.keyframes_published == 0) {
    std::fprintf(stderr,
                 "msvio run: error: no state was estimated (%d images, %d IMU samples used; final status '%s'%s): "
                 "see the events in %s/summary.json\n",
                 run.images, run.imu_samples, toString(run.final_status),
                 run.final_status == EstimatorStatus::kWaitingForMotion ? ", the data shows too little motion" : "",
                 out_dir.c_str());
    return 1;
  }
  return 0;
}

void printSummary(const DatasetRunResult& run, const nlohmann::json& summary, const std::string& out_dir,
                  bool wrote_calibration) {
  const double duration_s = summary["dataset_duration_s"], wall_s = summary["wall_time_s"];
  const auto& med = summary["median_ms"];
  std::printf("msvio run: %d images, %zu keyframe states, %d resets, %zu tracking segments, final status %s\n",
              run.images, run.keyframes_published, run.resets, run.segments.size(), toString(run.final_status));
  std::printf("  %.1f s of data in %.1f s (%.1fx real time); median per keyframe: front-end %.2f ms, "
              "optimize %.2f ms, marginalize %.2f ms\n",
              duration_s, wall_s, wall_s > 0 ? duration_s / wall_s : 0.0, med["frontend"].get<double>(),
              med["optimize"].get<double>(), med["marginalize"].get<double>());
  std::printf("  IMU noise: %s\n", run.imu_noise.c_str());
  if (summary["imu_acc_scale"]["estimated"].get<bool>()) {
    const auto& s = summary["imu_acc_scale"]["correction"];
    std::printf("  accelerometer scale estimated online: %+.2f %% / %+.2f %% / %+.2f %% (x / y / z)\n",
                100.0 * s[0].get<double>(), 100.0 * s[1].get<double>(), 100.0 * s[2].get<double>());
  }
  if (summary["imu_intrinsics"]["estimation"].get<std::string>() == "full") {
    const auto& a = summary["imu_intrinsics"]["L_a"];
    const auto& w = summary["imu_intrinsics"]["L_w"];
    std::printf(
        "  IMU intrinsics estimated online: L_a diagonal %.4f %.4f %.4f, L_w diagonal %.4f %.4f %.4f\n",
        a[0][0].get<double>(), a[1][1].get<double>(), a[2][2].get<double>(), w[0][0].get<double>(),
        w[1][1].get<double>(), w[2][2].get<double>());
  }
  for (const auto& c : summary["calibration"]) {
    if (!c["estimated_extrinsic"].get<bool>() && !c["estimated_time_offset"].get<bool>()) continue;
    std::printf("  %s calibration estimated online: extrinsic changed by %.3f deg / %.4f m, time offset %.2f ms "
                "(changed by %+.2f ms)\n",
                c["camera"].get<std::string>().c_str(), c["change_rotation_deg"].get<double>(),
                c["change_translation_m"].get<double>(), 1e3 * c["time_offset_s"].get<double>(),
                c["change_time_offset_ms"].get<double>());
  }
  for (const auto& e : run.events) std::printf("  event %s\n", e.c_str());
  const char* d = out_dir.c_str();
  std::printf("  wrote %s/%s, %s/%s, %s/%s, %s/%s, %s/timing.csv, %s/segments.csv, %s/summary.json%s%s%s\n", d,
              kKeyframesFile, d, kImuFile, d, kCovarianceFile, d, kStatesFile, d, d, d,
              wrote_calibration ? ", " : "", wrote_calibration ? d : "", wrote_calibration ? "/calibration.csv" : "");
  if (run.aux) {
    std::printf("  auxiliary estimator: %d source switches (largest step %.3f mm, %.4f deg); final stream in %s/%s "
                "and %s/%s\n",
                run.switch_stats.switches, run.switch_stats.max_position_step_m * 1e3,
                run.switch_stats.max_yaw_step_rad * 180.0 / M_PI, d, kImuFile, d, kOdometryFile);
  }
}

}  // namespace

std::vector<std::string> runOutputFiles() {
  return {kKeyframesFile, kImuFile,     kCovarianceFile, kStatesFile,
          kCalibrationFile, "timing.csv", "segments.csv",  "summary.json", kOdometryFile, kSelectionFile};
}

int runDatasetCommand(const std::string& dataset, const AppConfig& config, const std::string& out_dir,
                      const RunCommandOptions& opt, DatasetRunResult* result_out) {
  auto reader = openDataset(dataset, config.dataset);
  if (!reader.ok()) {
    std::fprintf(stderr, "msvio run: %s\n", reader.status().message().c_str());
    return 2;
  }
  if (Status s = checkStreams(*reader, config.estimator.master_camera); !s.ok()) {
    std::fprintf(stderr, "msvio run: %s\n", s.message().c_str());
    return 2;
  }
  Rig rig = rigFromDataset(*reader);
  if (!opt.kalibr_camchain.empty()) {
    // A Kalibr calibration replaces the dataset's sensor.yaml cameras (and, with an IMU file, its
    // IMU); without an IMU file the dataset's imu0 noise and T_BS stay.
    auto kalibr = readKalibrRig(opt.kalibr_camchain, opt.kalibr_imu);
    if (!kalibr.ok()) {
      std::fprintf(stderr, "msvio run: %s\n", kalibr.status().message().c_str());
      return 2;
    }
    if (opt.kalibr_imu.empty()) {
      kalibr->imu = rig.imu;
      kalibr->imu_source = rig.imu_source;
    }
    if (kalibr->cameras.size() < rig.cameras.size()) {
      std::fprintf(stderr, "msvio run: %s: %zu camera(s), but the dataset has %zu\n", opt.kalibr_camchain.c_str(),
                   kalibr->cameras.size(), rig.cameras.size());
      return 2;
    }
    kalibr->cameras.resize(rig.cameras.size());
    kalibr->depth = rig.depth;
    kalibr->rangefinder = rig.rangefinder;
    if (Status s = kalibr->validate(); !s.ok()) {
      std::fprintf(stderr, "msvio run: %s: %s\n", opt.kalibr_camchain.c_str(), s.message().c_str());
      return 2;
    }
    rig = std::move(*kalibr);
  }
  if (Status s = attachCameraMasks(rig, config.dataset.masks); !s.ok()) {
    std::fprintf(stderr, "msvio run: %s\n", s.message().c_str());
    return 2;
  }
  if (Status s = OutputFolder::checkTarget(out_dir, opt.force, runOutputFiles()); !s.ok()) {
    std::fprintf(stderr, "msvio run: %s\n", s.message().c_str());
    return 2;
  }
  const InterruptGuard interrupt;  // from here SIGINT/SIGTERM stop the run and keep its outputs
  // Everything is written into a staging folder next to out_dir that takes its place at the end:
  // out_dir never holds half a run or two runs mixed (run_outputs.h).
  auto folder = OutputFolder::stage(out_dir);
  if (!folder.ok()) {
    std::fprintf(stderr, "msvio run: %s\n", folder.status().message().c_str());
    return 1;
  }
  StreamedOutputs streamed;
  // The final stream: the auxiliary estimator runs with a rangefinder unless switched off, the
  // range-less rest mode without one when enabled (Estimator::create).
  const bool has_range = rig.rangefinder.has_value();
  const bool has_depth = !rig.depth.empty();
  const bool aux = auxRuns(config.estimator.odometry.aux, has_range, has_depth) ||
                   restModeRuns(config.estimator.odometry.aux, has_range, has_depth);
  if (Status s = streamed.open(*folder, config.estimator.window.calibration.any(), rig.cameras, aux,
                                 config.estimator.window.selection.record_features); !s.ok()) {
    std::fprintf(stderr, "msvio run: %s\n", s.message().c_str());
    return 1;
  }
  // The bar redraws one line with '\r': only on a terminal, not into logs or pipes.
  const bool show_bar = !opt.quiet && isatty(fileno(stderr));
  auto progress = [show_bar](double f) {
    if (!show_bar) return;
    const int width = 40, filled = static_cast<int>(f * width);
    std::fprintf(stderr, "\r[%s%s] %3d %%", std::string(filled, '#').c_str(), std::string(width - filled, ' ').c_str(),
                 static_cast<int>(100 * f));
  };
  const auto t0 = std::chrono::steady_clock::now();
  auto run = runEstimatorOnDataset(*reader, rig, config.estimator, progress, opt.realtime_speed, streamed.sinks(),
                                   [] { return InterruptGuard::received() != 0; });
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (show_bar) std::fprintf(stderr, "\n");
  const Status closed = streamed.close();
  if (!run.ok()) {
    std::fprintf(stderr, "msvio run: %s\n", run.status().message().c_str());
    return 2;
  }
  const int signal = InterruptGuard::received();
  const nlohmann::json summary =
      summaryJson(dataset, config, *reader, rig,
                  opt.kalibr_camchain.empty() ? "dataset sensor.yaml" : "kalibr " + opt.kalibr_camchain, *run,
                  opt.realtime_speed, wall_s, signal);
  // In this order, each only if everything before it succeeded: out_dir changes only at the
  // commit, and only to a complete folder.
  Status s = closed;
  if (s.ok()) s = writeSegmentsCsv(folder->file("segments.csv"), run->segments);
  if (s.ok()) s = writeTextFile(folder->file("summary.json"), summary.dump(2) + "\n");
  if (s.ok()) s = folder->commit();
  if (!s.ok()) {
    std::fprintf(stderr, "msvio run: error: %s; '%s' was left as it was\n", s.message().c_str(), out_dir.c_str());
    return 1;
  }
  if (!opt.quiet) printSummary(*run, summary, out_dir, config.estimator.window.calibration.any());
  const int rc = reportProblems(*reader, *run, out_dir, signal);
  if (result_out) *result_out = std::move(*run);
  return rc;
}

Command registerRunCommand(CLI::App& root) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* app = root.add_subcommand("run", "Run the estimator on a dataset (EuRoC/ASL folder with an IMU)");
  app->add_option("--dataset", args->dataset,
                  "dataset folder: EuRoC/ASL mav0 or its parent, with imu0 and images of the master camera (a "
                  "folder without IMU samples, e.g. TUM RGB-D, is refused with exit 2)")
      ->required();
  app->add_option("--config", args->config_file, "YAML configuration overlaid on the defaults (msvio config --dump)");
  app->add_option("--reference", args->reference,
                  "TUM file of the planned body (IMU) trajectory: the future poses of the information_gain trail "
                  "selection instead of constant velocity, aligned by yaw and position at the newest keyframe (= "
                  "estimator.window.selection.reference_file; with --config's strategy information_gain)");
  CLI::Option* camchain = app->add_option(
      "--kalibr-camchain", args->kalibr_camchain,
      "Kalibr camchain YAML (camN: T_cam_imu, intrinsics, distortion, resolution, timeshift_cam_imu) used instead "
      "of the dataset's camN/sensor.yaml");
  app->add_option("--kalibr-imu", args->kalibr_imu,
                  "Kalibr IMU YAML (noise densities, random walks, rate) used instead of imu0/sensor.yaml")
      ->needs(camchain);
  app->add_option("--out", args->out_dir,
                  "output folder: trajectories (TUM), covariances, timing.csv, segments.csv, summary.json; must be "
                  "new or empty unless --force")
      ->capture_default_str();
  app->add_flag("--force", args->force,
                "replace the outputs of a previous run in --out (only once this run is complete; a folder holding "
                "other files is never replaced)");
  app->add_flag("--selection-features", args->selection_features,
                "write selection.csv: each keyframe's tracked features with whether their trail was optimized "
                "(= estimator.window.selection.record_features: true; msvio eval draws them, Figs. 6.7-6.8)");
  app->add_flag("--quiet", args->quiet, "no progress bar or summary on the terminal (warnings and errors still)");
  app->add_flag("--realtime", args->realtime,
                "real-time mode: play the dataset back at its recorded rate, back-end on its own thread "
                "(= estimator.realtime: true; not deterministic)");
  CLI::Option* speed = app->add_option("--speed", args->speed,
                  "real-time mode: playback rate relative to the recording (2: twice as fast; implies --realtime)")
      ->check(CLI::Range(0.01, 100.0))
      ->capture_default_str();
  app->footer(
      "Exit status: 0 success; 1 a runtime failure or no state estimated; 2 bad input or usage; 130/143 stopped by "
      "SIGINT/SIGTERM (the outputs so far are written, summary.json has \"interrupted\": true).");
  return {app, [args, speed]() {
            AppConfig config;
            if (!args->config_file.empty()) {
              if (Status s = loadAppConfig(args->config_file, config); !s.ok()) {
                std::fprintf(stderr, "msvio run: %s\n", s.message().c_str());
                return 2;
              }
            }
            if (!args->reference.empty()) config.estimator.window.selection.reference_file = args->reference;
            if (args->realtime || speed->count() > 0) config.estimator.realtime = true;
            if (args->selection_features) config.estimator.window.selection.record_features = true;
            RunCommandOptions opt;
            opt.quiet = args->quiet;
            opt.force = args->force;
            opt.realtime_speed = args->speed;
            opt.kalibr_camchain = args->kalibr_camchain;
            opt.kalibr_imu = args->kalibr_imu;
            return runDatasetCommand(args->dataset, config, args->out_dir, opt, nullptr);
          }};
}

}  // namespace msvio::cli
