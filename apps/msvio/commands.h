#pragma once
/// @file Subcommand registration for the msvio CLI. Each cmd_<name>.cpp defines one
/// register function; main.cpp calls them in the order they appear in `--help`.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace msvio {
struct AppConfig;
struct DatasetRunResult;
}  // namespace msvio

namespace msvio::cli {

/// How runDatasetCommand runs and reports.
struct RunCommandOptions {
  bool quiet = false;           ///< no progress bar or summary on stdout (warnings and errors still go to stderr)
  bool force = false;           ///< replace a previous run's outputs in out_dir
  double realtime_speed = 1.0;  ///< real-time mode: playback rate (2 = twice the recorded rate)
  /// Kalibr calibration to use instead of the dataset's sensor.yaml files (io/rig_io.h
  /// readKalibrRig): the camchain, and optionally the IMU YAML (else the dataset's imu0 noise).
  std::string kalibr_camchain, kalibr_imu;
};

/// Runs the estimator on `dataset` with `config` and writes the outputs of `msvio run` into
/// `out_dir` (runOutputFiles(); staged next to it and moved into place when complete: see
/// pipeline/run_outputs.h); fills `result` (optional). SIGINT/SIGTERM stop the run with its
/// outputs written. Returns the exit code: 0; 1 runtime failure or no state estimated; 2 bad
/// input or a non-empty out_dir without `force`; 130/143 interrupted (cmd_run.cpp).
int runDatasetCommand(const std::string& dataset, const AppConfig& config, const std::string& out_dir,
                      const RunCommandOptions& options, DatasetRunResult* result = nullptr);

/// The files runDatasetCommand writes into its folder.
std::vector<std::string> runOutputFiles();

/// A registered subcommand: its CLI11 node and the action run when it is selected.
/// The action returns the process exit code (0 success, 1 runtime failure, 2 bad input).
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

/// A registrar adds one subcommand to the root app and returns it.
using Registrar = Command (*)(CLI::App& root);

/// All registrars, in help order (defined in main.cpp).
const std::vector<Registrar>& registrars();

// One declaration per cmd_<name>.cpp (add yours here and to the list in main.cpp).
Command registerConfigCommand(CLI::App& root);
Command registerEvalCommand(CLI::App& root);
Command registerDemoCommand(CLI::App& root);
Command registerSimCommand(CLI::App& root);
Command registerRunCommand(CLI::App& root);

}  // namespace msvio::cli
