// `msvio demo`: the embedded default job — simulate an EuRoC-like room flight, run the
// estimator on its rendered images and IMU, and evaluate the result against ground truth.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "commands.h"
#include "demo_scenario.h"
#include "msvio/eval/eval_files.h"
#include "msvio/sim/dataset.h"
#include "msvio/sim/scenario.h"
#include "msvio/pipeline/app_config.h"
#include "msvio/pipeline/run_outputs.h"

namespace msvio::cli {
namespace {

struct DemoArgs {
  std::string out_dir = "msvio_demo";
  std::string scenario;  // empty: the embedded default (scenarios/euroc_room.yaml)
  int seed = 1;
  double duration = 30.0;
  bool no_report = false;
  bool force = false;
};

/// What the demo writes into its folder (with --force, exactly these are replaced).
std::vector<std::string> demoEntries() {
  return {"scenario.yaml", "dataset", "run", "eval.json", "aligned_estimate.tum", "report.html"};
}

/// A previous demo's entries go before anything is written, so the folder never mixes two demos.
Status clearOutFolder(const DemoArgs& a) {
  const std::vector<std::string> entries = demoEntries();
  if (Status s = OutputFolder::checkTarget(a.out_dir, a.force, entries); !s.ok()) return s;
  std::error_code ec;
  for (const auto& name : entries) {
    std::filesystem::remove_all(std::filesystem::path(a.out_dir) / name, ec);
    if (ec) return Status::Errorf("cannot remove '{}/{}': {}", a.out_dir, name, ec.message());
  }
  return Status::Ok();
}

int run(const DemoArgs& a) {
  if (Status s = clearOutFolder(a); !s.ok()) {
    std::fprintf(stderr, "msvio demo: %s\n", s.message().c_str());
    return 2;
  }
  auto scenario = loadDemoScenario(a.scenario, a.out_dir);
  if (!scenario.ok()) {
    std::fprintf(stderr, "msvio demo: %s\n", scenario.status().message().c_str());
    return 2;
  }
  scenario->opts.duration_s = a.duration;
  scenario->opts.seed = a.seed;
  scenario->cameras.resize(std::min<size_t>(scenario->cameras.size(), 1));  // monocular estimator
  scenario->depth.clear();
  const std::string data_dir = a.out_dir + "/dataset", run_dir = a.out_dir + "/run";
  std::printf("msvio demo 1/3: simulating %.0f s of '%s' (seed %d) into %s ...\n", a.duration,
              scenario->opts.name.c_str(), a.seed, data_dir.c_str());
  auto stats = sim::writeSimDataset(*scenario, data_dir);
  if (!stats.ok()) {
    std::fprintf(stderr, "msvio demo: %s\n", stats.status().message().c_str());
    return 1;
  }
  std::printf("msvio demo 2/3: running the estimator (config: defaults) ...\n");
  AppConfig config;
  config.dataset.cameras = {"cam0"};
  if (int rc = runDatasetCommand(data_dir, config, run_dir, RunCommandOptions{}); rc != 0) return rc;

  std::printf("\nmsvio demo 3/3: evaluating against the simulator's ground truth (4-DOF alignment, H.3.2)\n");
  eval::ReportInputs in;
  in.est_path = run_dir + "/trajectory_keyframes.tum";
  in.cov_path = run_dir + "/covariance_keyframes.txt";
  in.gt_path = data_dir + "/mav0/state_groundtruth_estimate0/data.csv";
  in.title = fmt::format("msvio demo: {} ({} s, seed {})", scenario->opts.name, a.duration, a.seed);
  eval::EvalOptions opt;
  opt.alignment.method = "4dof";
  Result<eval::FileEvaluation> fe = eval::evaluateFiles(in, opt);
  if (!fe.ok()) {
    std::fprintf(stderr, "msvio demo: %s\n", fe.status().message().c_str());
    return 1;
  }
  std::fputs(eval::formatTable(fe->result).c_str(), stdout);
  eval::EvalOutputs out;
  out.json_path = a.out_dir + "/eval.json";
  out.aligned_path = a.out_dir + "/aligned_estimate.tum";
  if (!a.no_report) out.html_path = a.out_dir + "/report.html";
  if (Status s = eval::writeEvalOutputs(*fe, out); !s.ok()) {
    std::fprintf(stderr, "msvio demo: %s\n", s.message().c_str());
    return 1;
  }
  std::printf("\njson   : %s\n", out.json_path.c_str());
  if (!a.no_report) std::printf("report : %s (open in a browser; works offline)\n", out.html_path.c_str());
  return 0;
}

}  // namespace

Command registerDemoCommand(CLI::App& root) {
  auto args = std::make_shared<DemoArgs>();
  CLI::App* app = root.add_subcommand(
      "demo",
      "Simulate an EuRoC-like room flight (rendered images + IMU + ground truth), run the estimator on it, and "
      "evaluate the trajectory (table, JSON and an offline HTML report).");
  app->add_option("--out", args->out_dir,
                  "output folder (dataset/, run/, eval.json, report.html); must be new or empty unless --force")
      ->capture_default_str();
  app->add_option("--scenario", args->scenario,
                  fmt::format("simulator scenario file (scenarios/*.yaml); default: {}, built into msvio "
                              "(written to OUT/scenario.yaml)",
                              embeddedDemoScenarioSource()));
  app->add_option("--seed", args->seed, "simulation seed (noise, textures)")->capture_default_str();
  app->add_option("--duration", args->duration, "[s] length of the flight")
      ->check(CLI::Range(5.0, 600.0))
      ->capture_default_str();
  app->add_flag("--no-report", args->no_report, "do not write the HTML report");
  app->add_flag("--force", args->force,
                "replace a previous demo in --out (a folder holding files the demo does not write is never touched)");
  return Command{app, [args]() { return run(*args); }};
}

}  // namespace msvio::cli
