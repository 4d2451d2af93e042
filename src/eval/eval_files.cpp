#include "msvio/eval/eval_files.h"

#include <filesystem>

#include "msvio/io/euroc_reader.h"
#include "msvio/io/trajectory_io.h"

namespace msvio::eval {
namespace {

Status makeParent(const std::string& path) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (parent.empty()) return Status::Ok();
  std::error_code ec;
  std::filesystem::create_directories(parent, ec);
  if (ec) return Status::Errorf("{}: cannot create folder: {}", parent.string(), ec.message());
  return Status::Ok();
}

/// Levels `gt` by the gravity measured with the IMU of the EuRoC dataset at `dataset`
/// (reference_gravity.h). The ground truth must be the IMU's pose with rotation: vicon0 (the
/// marker frame) and position-only data are refused.
Result<ReferenceGravity> levelWithDatasetImu(const std::string& dataset, const ReferenceGravityOptions& options,
                                             io::GroundTruth* gt, std::vector<std::string>* notes) {
  if (!gt->has_rotation || gt->format == "euroc-vicon") {
    return Status::Errorf(
        "--level-with-imu needs the IMU's pose with rotation as ground truth (EuRoC state_groundtruth_estimate0 or "
        "a TUM file of it), not {} data",
        gt->format);
  }
  DatasetOptions dopt;
  dopt.check_image_files = false;
  dopt.use_depth = false;
  dopt.use_range = false;
  Result<DatasetReader> reader = openEuroc(dataset, dopt, "eval");
  if (!reader.ok()) return reader.status().withContext("reading the IMU for --level-with-imu");
  const std::optional<ImuCalibration>& calib = reader->imu();
  if (!calib) return Status::Errorf("{}: no imu0/ for --level-with-imu", dataset);
  // EuRoC's state_groundtruth_estimate0 is the IMU's pose, and its imu0 T_BS is the identity. A
  // rotated IMU is rotated into the body; a lever arm would add ω̇ × p + ω × (ω × p), not modelled.
  if (calib->T_bi.p.norm() > 0.01) {
    return Status::Errorf("{}: imu0 sits {:.3f} m from the body origin; --level-with-imu models no lever arm",
                          dataset, calib->T_bi.p.norm());
  }
  std::vector<ImuSample> imu = reader->imuSamples();
  for (ImuSample& s : imu) s.acc = calib->T_bi.q * s.acc;
  Result<ReferenceGravity> g = estimateReferenceGravity(gt->poses, imu, options);
  if (!g.ok()) return g.status().withContext(dataset);
  levelGroundTruth(g->R_level, gt);
  notes->push_back(fmt::format(
      "ground truth levelled by the gravity of {}'s IMU: its frame was tilted {:.3f}° (1σ {:.3f}°; {} windows of "
      "{} s, |g| {:.3f} m/s², b_a [{:.3f} {:.3f} {:.3f}] m/s²)",
      dataset, g->tilt_deg, g->tilt_sigma_deg, g->windows, 2.0 * options.window, g->gravity.norm(), g->acc_bias.x(),
      g->acc_bias.y(), g->acc_bias.z()));
  return g;
}

}  // namespace

Result<FileEvaluation> evaluateFiles(const ReportInputs& inputs, const EvalOptions& options) {
  FileEvaluation fe;
  fe.inputs = inputs;
  io::ReadReport est_report, gt_report, cov_report;
  Result<Trajectory> est = io::readTumTrajectory(inputs.est_path, &est_report);
  if (!est.ok()) return est.status().withContext("reading the estimate");
  Result<io::GroundTruth> gt = io::readGroundTruth(inputs.gt_path, &gt_report);
  if (!gt.ok()) return gt.status().withContext("reading the ground truth");
  std::optional<io::CovarianceSeries> cov;
  if (!inputs.cov_path.empty()) {
    Result<io::CovarianceSeries> c = io::readCovariance(inputs.cov_path, &cov_report);
    if (!c.ok()) return c.status().withContext("reading the covariance");
    cov = std::move(c).value();
  }
  for (const auto* r : {&est_report, &gt_report, &cov_report}) {
    fe.read_warnings.insert(fe.read_warnings.end(), r->warnings.begin(), r->warnings.end());
  }
  std::optional<ReferenceGravity> reference_gravity;
  std::vector<std::string> level_notes;
  if (!inputs.level_imu_dataset.empty()) {
    Result<ReferenceGravity> g =
        levelWithDatasetImu(inputs.level_imu_dataset, options.reference_gravity, &*gt, &level_notes);
    if (!g.ok()) return g.status();
    reference_gravity = *g;
  }
  Result<EvaluationResult> res = evaluateTrajectory(*est, *gt, cov ? &*cov : nullptr, options);
  if (!res.ok()) return res.status();
  fe.result = std::move(res).value();
  fe.result.reference_gravity = reference_gravity;
  fe.result.notes.insert(fe.result.notes.begin(), level_notes.begin(), level_notes.end());
  if (!inputs.states_path.empty()) {
    io::ReadReport states_report;
    Result<std::vector<io::StampedState>> states = io::readStates(inputs.states_path, &states_report);
    if (!states.ok()) return states.status().withContext("reading the states");
    fe.read_warnings.insert(fe.read_warnings.end(), states_report.warnings.begin(), states_report.warnings.end());
    Result<StateComparison> cmp = compareStates(*states, *gt, fe.result.time_offset, options.association.max_gt_gap,
                                                   &fe.result.alignment);
    if (!cmp.ok()) return cmp.status().withContext(inputs.states_path);
    fe.result.states = std::move(cmp).value();
  }
  if (!inputs.calibration.csv_path.empty()) {
    Result<CalibrationComparison> cmp =
        compareCalibrationFiles(inputs.calibration, options.consistency.confidence, &fe.read_warnings);
    if (!cmp.ok()) return cmp.status();
    fe.result.notes.insert(fe.result.notes.end(), cmp->notes.begin(), cmp->notes.end());
    fe.result.calibration = std::move(cmp).value();
  }
  // The final stream's source and state (msvio run's odometry.csv): given, or next to an estimate
  // named trajectory_imu.tum (the final stream, docs/formats.md).
  std::string odometry_path = inputs.odometry_path;
  if (odometry_path.empty()) {
    const std::filesystem::path est_path(inputs.est_path);
    const std::filesystem::path next = est_path.parent_path() / "odometry.csv";
    std::error_code ec;
    if (est_path.filename() == "trajectory_imu.tum" && std::filesystem::is_regular_file(next, ec)) {
      odometry_path = next.string();
      fe.result.notes.push_back("source and state of the final stream from " + odometry_path +
                                " (next to the estimate)");
    }
  }
  if (!odometry_path.empty()) {
    Result<OdometryTimeline> tl = readOdometryTimeline(odometry_path);
    if (!tl.ok()) return tl.status().withContext("reading the odometry source and state");
    fe.result.odometry = std::move(tl).value();
    fe.inputs.odometry_path = odometry_path;
  }
  // Selected vs ignored features (msvio run --selection-features): given, or next to the estimate.
  std::string selection_path = inputs.selection_path;
  if (selection_path.empty()) {
    const std::filesystem::path next = std::filesystem::path(inputs.est_path).parent_path() / "selection.csv";
    std::error_code ec;
    if (std::filesystem::is_regular_file(next, ec)) {
      selection_path = next.string();
      fe.result.notes.push_back("selected and ignored features from " + selection_path + " (next to the estimate)");
    }
  }
  if (!selection_path.empty()) {
    Result<SelectionFeatures> sf = readSelectionFeatures(selection_path);
    if (!sf.ok()) return sf.status().withContext("reading the selected features");
    fe.result.selection = std::move(sf).value();
    fe.inputs.selection_path = selection_path;
  }
  if (!fe.read_warnings.empty()) {
    fe.result.notes.push_back(std::to_string(fe.read_warnings.size()) +
                              " input rows were skipped or dropped (malformed, NaN, unsorted or duplicate); first: " +
                              fe.read_warnings.front());
  }
  return fe;
}

Status writeEvalOutputs(const FileEvaluation& fe, const EvalOutputs& out) {
  if (!out.json_path.empty()) {
    if (Status s = makeParent(out.json_path); !s.ok()) return s;
    if (Status s = writeTextFile(out.json_path, toJson(fe.result, fe.inputs, out.json_series)); !s.ok()) return s;
  }
  if (!out.html_path.empty()) {
    if (Status s = makeParent(out.html_path); !s.ok()) return s;
    if (Status s = writeTextFile(out.html_path, toHtml(fe.result, fe.inputs)); !s.ok()) return s;
  }
  if (!out.aligned_path.empty()) {
    if (Status s = makeParent(out.aligned_path); !s.ok()) return s;
    if (Status s = io::writeTumTrajectory(out.aligned_path, fe.result.aligned,
                                          "aligned estimate (" + fe.result.alignment.method + "), ground-truth clock");
        !s.ok()) {
      return s;
    }
  }
  return Status::Ok();
}

}  // namespace msvio::eval
