// `msvio demo`: until the estimator lands, demonstrates the evaluation on a synthetic estimate
// of an analytic room flight (docs/eval.md). It will become simulate → estimate → evaluate.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "commands.h"
#include "msvio/eval/eval_files.h"
#include "msvio/eval/synthetic.h"
#include "msvio/io/trajectory_io.h"

namespace msvio::cli {
namespace {

struct DemoArgs {
  std::string out_dir = "msvio_demo";
  uint64_t seed = 1;
  bool no_report = false;
  double duration = 60.0;
};

int run(const DemoArgs& a) {
  std::printf(
      "msvio demo: the estimator does not exist yet. This demo evaluates a SYNTHETIC estimate:\n"
      "  ground truth = an analytic %.0f s flight in a 5x5x3 m room (200 Hz);\n"
      "  estimate     = that flight at 100 Hz with a random-walk drift, noise, a yawed and shifted\n"
      "                 world frame and a 30 ms clock offset (seed %llu), plus its exact covariance.\n"
      "The numbers below measure the evaluation tool, not an estimator.\n\n",
      a.duration, static_cast<unsigned long long>(a.seed));
  std::error_code ec;
  std::filesystem::create_directories(a.out_dir, ec);
  if (ec) {
    std::fprintf(stderr, "msvio demo: error: %s: cannot create folder: %s\n", a.out_dir.c_str(), ec.message().c_str());
    return 1;
  }
  const Timestamp t0 = 1'700'000'000LL * kNsPerSec;  // an epoch-like start, as real logs have
  const Trajectory gt = eval::roomFlightTrajectory(a.duration, 200.0, t0);
  eval::SyntheticEstimateOptions so;
  const eval::SyntheticEstimate se = eval::makeSyntheticEstimate(a.duration, t0, so, a.seed);
  eval::ReportInputs in;
  in.gt_path = a.out_dir + "/groundtruth.tum";
  in.est_path = a.out_dir + "/estimate.tum";
  in.cov_path = a.out_dir + "/estimate_cov.txt";
  in.title = "msvio demo: evaluation of a SYNTHETIC estimate (no estimator yet)";
  for (const Status& s :
       {io::writeTumTrajectory(in.gt_path, gt, "msvio demo: analytic room flight (ground truth)"),
        io::writeTumTrajectory(in.est_path, se.estimate, fmt::format("msvio demo: SYNTHETIC estimate, seed {}", a.seed)),
        io::writeCovariance(in.cov_path, se.covariance, "msvio demo: covariance of the synthetic estimate")}) {
    if (!s.ok()) {
      std::fprintf(stderr, "msvio demo: error: %s\n", s.message().c_str());
      return 1;
    }
  }
  eval::EvalOptions opt;
  opt.time_offset.mode = "estimate";
  opt.alignment.method = "4dof-initial";  // H.3.1, the alignment the thesis uses for consistency plots
  Result<eval::FileEvaluation> fe = eval::evaluateFiles(in, opt);
  if (!fe.ok()) {
    std::fprintf(stderr, "msvio demo: error: %s\n", fe.status().message().c_str());
    return 1;
  }
  std::fputs(eval::formatTable(fe->result).c_str(), stdout);
  std::printf("\ntrue values: time offset %+.6f s, frame yaw %+.4f deg (alignment recovers the inverse)\n",
              so.time_offset, -so.frame_yaw * 180.0 / M_PI);
  eval::EvalOutputs out;
  out.json_path = a.out_dir + "/eval.json";
  out.aligned_path = a.out_dir + "/aligned_estimate.tum";
  if (!a.no_report) out.html_path = a.out_dir + "/report.html";
  if (Status s = eval::writeEvalOutputs(*fe, out); !s.ok()) {
    std::fprintf(stderr, "msvio demo: error: %s\n", s.message().c_str());
    return 1;
  }
  std::printf("\ninputs : %s, %s, %s\njson   : %s\n", in.gt_path.c_str(), in.est_path.c_str(), in.cov_path.c_str(),
              out.json_path.c_str());
  if (!a.no_report) std::printf("report : %s (open in a browser; works offline)\n", out.html_path.c_str());
  std::printf("The estimate above is SYNTHETIC; `msvio demo` will run the real estimator once it lands.\n");
  return 0;
}

}  // namespace

Command registerDemoCommand(CLI::App& root) {
  auto args = std::make_shared<DemoArgs>();
  CLI::App* app = root.add_subcommand(
      "demo",
      "Demonstrate msvio. For now (no estimator yet): write an analytic room-flight ground truth and a SYNTHETIC "
      "estimate with known drift, frame and clock offset, then evaluate it as `msvio eval` would (time-offset "
      "estimation, 4-DOF initial-pose alignment, NEES).");
  app->add_option("--out", args->out_dir, "output folder (created if missing)")->capture_default_str();
  app->add_option("--seed", args->seed, "random seed of the synthetic estimate")->capture_default_str();
  app->add_option("--duration", args->duration, "[s] length of the flight")
      ->check(CLI::Range(5.0, 3600.0))
      ->capture_default_str();
  app->add_flag("--no-report", args->no_report, "do not write the HTML report");
  return Command{app, [args]() { return run(*args); }};
}

}  // namespace msvio::cli
