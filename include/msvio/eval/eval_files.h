#pragma once
/// @file File-level evaluation used by `msvio eval` and `msvio demo`: read an estimate, ground
/// truth (auto-detected format) and optional covariance, evaluate, and write the outputs.

#include <string>
#include <vector>

#include "msvio/core/status.h"
#include "msvio/eval/evaluate.h"
#include "msvio/eval/report.h"

namespace msvio::eval {

/// Everything read and computed from the input files.
struct FileEvaluation {
  ReportInputs inputs;
  EvaluationResult result;
  std::vector<std::string> read_warnings;  ///< "file:line: why" for skipped / dropped rows
};

/// Reads the inputs (errors name the file) and evaluates them (errors name the stage).
Result<FileEvaluation> evaluateFiles(const ReportInputs& inputs, const EvalOptions& options);

/// Where to write outputs; empty paths are skipped.
struct EvalOutputs {
  std::string json_path;
  std::string html_path;
  std::string aligned_path;  ///< aligned estimate as TUM, on the ground-truth clock
  bool json_series = true;   ///< include per-pose arrays in the JSON
};

/// Writes the requested outputs, creating parent folders.
Status writeEvalOutputs(const FileEvaluation& evaluation, const EvalOutputs& outputs);

}  // namespace msvio::eval
