// `msvio eval`: trajectory evaluation against ground truth (thesis Appendix H, docs/eval.md).
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "commands.h"
#include "msvio/eval/eval_files.h"

namespace msvio::cli {
namespace {

struct EvalArgs {
  eval::ReportInputs inputs;
  eval::EvalOptions options;
  std::string align_subset = "all";
  double time_offset = 0.0;
  bool estimate_offset = false;
  std::string out_dir;
  std::string json_path;
  std::string html_path;
  bool no_series = false;
  bool quiet = false;
};

/// "all" | "first:SECONDS" | "even:K" into the alignment options.
Status parseSubset(const std::string& text, eval::AlignmentOptions* a) {
  if (text == "all") {
    a->subset = "all";
    return Status::Ok();
  }
  const auto colon = text.find(':');
  const std::string kind = text.substr(0, colon);
  const std::string value = colon == std::string::npos ? "" : text.substr(colon + 1);
  try {
    std::size_t used = 0;
    if (kind == "first" && !value.empty()) {
      a->subset = "first";
      a->first_duration = std::stod(value, &used);
    } else if (kind == "even" && !value.empty()) {
      a->subset = "even";
      a->even_count = std::stoi(value, &used);
    } else {
      used = std::string::npos;
    }
    if (used != value.size()) throw std::invalid_argument(text);
  } catch (const std::exception&) {
    return Status::Errorf("--align-subset '{}': expected all, first:SECONDS or even:COUNT", text);
  }
  return Status::Ok();
}

int run(EvalArgs& a) {
  if (Status s = parseSubset(a.align_subset, &a.options.alignment); !s.ok()) {
    std::fprintf(stderr, "msvio eval: %s\n", s.message().c_str());
    return 2;
  }
  const eval::CalibrationInputs& cal = a.inputs.calibration;
  if (!cal.csv_path.empty() && cal.truth_files.empty() && cal.dataset_path.empty()) {
    std::fprintf(stderr, "msvio eval: --calibration needs --calibration-truth or --calibration-dataset\n");
    return 2;
  }
  a.options.time_offset.mode = a.estimate_offset ? "estimate" : "given";
  a.options.time_offset.offset = a.time_offset;
  if (Status s = validateOptions(a.options); !s.ok()) {
    std::fprintf(stderr, "msvio eval: %s\n", s.message().c_str());
    return 2;
  }
  Result<eval::FileEvaluation> fe = eval::evaluateFiles(a.inputs, a.options);
  if (!fe.ok()) {
    std::fprintf(stderr, "msvio eval: error: %s\n", fe.status().message().c_str());
    return 2;
  }
  eval::EvalOutputs out;
  out.json_series = !a.no_series;
  if (!a.out_dir.empty()) {
    out.json_path = a.out_dir + "/eval.json";
    out.html_path = a.out_dir + "/report.html";
    out.aligned_path = a.out_dir + "/aligned_estimate.tum";
  }
  if (!a.json_path.empty()) out.json_path = a.json_path;
  if (!a.html_path.empty()) out.html_path = a.html_path;
  if (!a.quiet) std::fputs(eval::formatTable(fe->result).c_str(), stdout);
  if (Status s = eval::writeEvalOutputs(*fe, out); !s.ok()) {
    std::fprintf(stderr, "msvio eval: error: %s\n", s.message().c_str());
    return 1;
  }
  if (!a.quiet) {
    if (!out.json_path.empty()) std::printf("json  : %s\n", out.json_path.c_str());
    if (!out.html_path.empty()) std::printf("report: %s\n", out.html_path.c_str());
    if (!out.aligned_path.empty()) std::printf("aligned estimate: %s\n", out.aligned_path.c_str());
  }
  return 0;
}

}  // namespace

Command registerEvalCommand(CLI::App& root) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* app = root.add_subcommand(
      "eval",
      "Evaluate an estimated trajectory against ground truth (thesis Appendix H): time offset, interpolation over the "
      "overlap, alignment, ATE / final drift / RPE, and NEES when a covariance is given. Prints a table; writes JSON "
      "and a self-contained HTML report on request. See docs/eval.md.");
  eval::EvalOptions& o = args->options;
  app->add_option("--est", args->inputs.est_path, "estimated trajectory, TUM format 't x y z qx qy qz qw' [s, m]")
      ->required();
  app->add_option("--gt", args->inputs.gt_path,
                  "ground truth: EuRoC CSV (state_groundtruth_estimate0, vicon0 or leica0 data.csv), a TUM file, or "
                  "an EuRoC dataset folder; the format is detected")
      ->required();
  app->add_option("--cov", args->inputs.cov_path,
                  "pose covariance side file: 't' + 21 upper-triangle entries of the 6x6 covariance of "
                  "[dp_world, dtheta_body] (docs/eval.md); enables 3-sigma plots and NEES");
  app->add_option("--states", args->inputs.states_path,
                  "msvio run's states.csv: velocity and IMU biases with sigma, compared with a ground truth that has "
                  "them (EuRoC state_groundtruth_estimate0): RMS, NEES and bias plots in the report");
  app->add_option("--level-with-imu", args->inputs.level_imu_dataset,
                  "EuRoC dataset whose imu0/ was recorded with the ground truth: level the ground truth's world by "
                  "the gravity that IMU measures before aligning (a motion-capture frame is tilted a few tenths of a "
                  "degree, which no 4-DOF alignment removes; docs/eval.md)");
  app->add_option("--odometry", args->inputs.odometry_path,
                  "msvio run's odometry.csv: the final stream's source and state over time, plotted with the "
                  "switch instants (default: the odometry.csv next to an --est named trajectory_imu.tum)");
  app->add_option("--selection", args->inputs.selection_path,
                  "msvio run's selection.csv (--selection-features): selected vs ignored features in the report "
                  "(default: selection.csv next to the estimate, if there)");
  auto* calibration = app->add_option(
      "--calibration", args->inputs.calibration.csv_path,
      "msvio run's calibration.csv (online extrinsics and time offsets with sigma) compared with a truth "
      "(--calibration-truth, --calibration-dataset): error, error/sigma, NEES per camera, plots in the report");
  app->add_option("--calibration-truth", args->inputs.calibration.truth_files,
                  "[CAMERA=]FILE: a camera sensor.yaml with the true calibration (msvio sim's "
                  "mav0/camN/sensor_truth.yaml); repeat per camera; without CAMERA= the file's folder names it")
      ->needs(calibration);
  app->add_option("--calibration-dataset", args->inputs.calibration.dataset_path,
                  "dataset folder: mav0/CAMERA/sensor_truth.yaml for each camera of calibration.csv without a "
                  "--calibration-truth (else its sensor.yaml, the nominal value, with a note); imu0/sensor.yaml "
                  "gives the IMU frame of sigma_p")
      ->needs(calibration);
  app->add_option("--align", o.alignment.method,
                  "alignment: 4dof-initial (first pose, H.4-H.6), 4dof (position+yaw least squares, H.7-H.12), se3, "
                  "sim3 (Umeyama), none")
      ->check(CLI::IsMember({"4dof-initial", "4dof", "se3", "sim3", "none"}))
      ->capture_default_str();
  app->add_option("--align-subset", args->align_subset,
                  "poses used by 4dof/se3/sim3: all, first:SECONDS (initial segment), even:COUNT (evenly spaced)")
      ->capture_default_str();
  auto* given = app->add_option("--time-offset", args->time_offset,
                                "[s] known offset added to estimate stamps (t_gt = t_est + offset)")
                    ->capture_default_str();
  app->add_flag("--estimate-time-offset", args->estimate_offset,
                "estimate the offset by aligning angular-speed norms (H.1)")
      ->excludes(given);
  app->add_option("--max-time-offset", o.time_offset.search_range, "[s] search +-this when estimating the offset")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app->add_option("--offset-smoothing", o.time_offset.smoothing_sigma,
                  "[s] Gaussian smoothing sigma of the angular-speed signals")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app->add_option("--offset-derivative-interval", o.time_offset.derivative_interval,
                  "[s] angular speed from pose pairs at least this far apart (0 = consecutive poses)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app->add_option("--offset-rate", o.time_offset.resample_rate, "[Hz] resampling rate of the offset search")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app->add_option("--offset-signal", o.time_offset.signal,
                  "signal for the offset search: angular_speed, or linear_speed (position-only ground truth)")
      ->check(CLI::IsMember({"angular_speed", "linear_speed"}))
      ->capture_default_str();
  app->add_option("--interp", o.association.interpolation, "ground-truth position interpolation (rotation: SLERP)")
      ->check(CLI::IsMember({"linear", "cubic"}))
      ->capture_default_str();
  app->add_option("--max-gt-gap", o.association.max_gt_gap,
                  "[s] estimate poses inside a longer ground-truth gap are dropped")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app->add_option("--rpe-lengths", o.rpe.lengths, "[m] RPE sub-trajectory lengths, comma-separated (overrides fractions)")
      ->delimiter(',');
  app->add_option("--rpe-fractions", o.rpe.length_fractions,
                  "RPE lengths as fractions of the ground-truth path length, comma-separated")
      ->delimiter(',')
      ->capture_default_str();
  app->add_option("--rpe-stride", o.rpe.stride, "start an RPE sub-trajectory at every N-th pose")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app->add_option("--confidence", o.consistency.confidence, "probability of the NEES chi-square bounds")
      ->check(CLI::Range(0.5, 0.9999))
      ->capture_default_str();
  app->add_option("--cov-stamp-tolerance", o.consistency.stamp_tolerance,
                  "[s] covariance rows match estimate poses within this time difference")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app->add_option("--out", args->out_dir,
                  "output folder: eval.json, report.html and aligned_estimate.tum (created if missing)");
  app->add_option("--json", args->json_path, "write the JSON result here (overrides --out's eval.json)");
  app->add_option("--html", args->html_path, "write the HTML report here (overrides --out's report.html)");
  app->add_flag("--no-series", args->no_series, "leave the per-pose error arrays out of the JSON");
  app->add_option("--title", args->inputs.title, "title of the HTML report")->capture_default_str();
  app->add_flag("-q,--quiet", args->quiet, "do not print the table");
  return Command{app, [args]() { return run(*args); }};
}

}  // namespace msvio::cli
