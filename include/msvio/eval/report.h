#pragma once
/// @file Output of an evaluation: a plain-text table, a JSON document with every number, and
/// one self-contained HTML report (inline SVG plots drawn here, no scripts, no network).

#include <string>

#include "msvio/core/status.h"
#include "msvio/eval/calibration.h"
#include "msvio/eval/evaluate.h"

namespace msvio::eval {

/// Where the inputs came from (shown in the report and the JSON).
struct ReportInputs {
  std::string est_path;
  std::string gt_path;
  std::string cov_path;  ///< empty when no covariance was given
  std::string states_path;  ///< msvio run's states.csv; empty when not given
  CalibrationInputs calibration;  ///< msvio run's calibration.csv and its truths; csv_path empty when not given
  /// msvio run's odometry.csv (the final stream's source and state per row); empty: none, or the
  /// odometry.csv next to an estimate named trajectory_imu.tum (eval_files.h)
  std::string odometry_path;
  /// msvio run's selection.csv (selected vs ignored features per keyframe); empty: none, or the
  /// selection.csv next to the estimate (eval_files.h)
  std::string selection_path;
  /// EuRoC dataset whose imu0/ was recorded with the ground truth: the ground truth's world frame is
  /// levelled by the gravity that IMU measures before the alignment (reference_gravity.h); empty: not
  std::string level_imu_dataset;
  std::string title = "msvio trajectory evaluation";
};

/// Human-readable summary table (monospace).
std::string formatTable(const EvaluationResult& result);

/// JSON text: inputs, options, time offset, association counts, alignment, ATE, drift, RPE,
/// NEES, and (when include_series) the per-pose error series.
std::string toJson(const EvaluationResult& result, const ReportInputs& inputs, bool include_series = true);

/// The HTML report as a string.
std::string toHtml(const EvaluationResult& result, const ReportInputs& inputs);

/// Writes `text` to `path`; error Status naming the file on failure.
Status writeTextFile(const std::string& path, const std::string& text);

}  // namespace msvio::eval
