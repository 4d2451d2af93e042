#pragma once
/// @file The whole trajectory evaluation of thesis Appendix H in one call: time offset (H.1),
/// ground-truth interpolation over the overlap (H.2), alignment (H.3), metrics (H.4) and,
/// when a covariance is supplied, covariance alignment and NEES (H.5).

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "msvio/core/params.h"
#include "msvio/core/pose.h"
#include "msvio/core/status.h"
#include "msvio/eval/alignment.h"
#include "msvio/eval/association.h"
#include "msvio/eval/calibration.h"
#include "msvio/eval/consistency.h"
#include "msvio/eval/metrics.h"
#include "msvio/eval/odometry_timeline.h"
#include "msvio/eval/reference_gravity.h"
#include "msvio/eval/selection_features.h"
#include "msvio/eval/states.h"
#include "msvio/eval/time_offset.h"
#include "msvio/io/trajectory_io.h"

namespace msvio::eval {

/// All evaluation parameters, one section per stage.
struct EvalOptions {
  TimeOffsetOptions time_offset;
  AssociationOptions association;
  AlignmentOptions alignment;
  RpeOptions rpe;
  ConsistencyOptions consistency;
  ReferenceGravityOptions reference_gravity;

  template <class V>
  void visitFields(V& v) {
    v.section("time_offset", time_offset, "estimate-to-ground-truth clock offset (H.1)");
    v.section("association", association, "ground-truth interpolation over the overlap (H.2)");
    v.section("alignment", alignment, "frame alignment (H.3)");
    v.section("rpe", rpe, "relative pose error sub-trajectory lengths");
    v.section("consistency", consistency, "covariance alignment and NEES (H.5)");
    v.section("reference_gravity", reference_gravity,
              "levelling the ground truth by the gravity its own IMU measures (eval_files: --level-with-imu)");
  }
};

/// Per associated pose errors, for plots and the JSON dump.
struct PoseErrorSeries {
  std::vector<double> t;                          ///< [s] since the first associated stamp
  std::vector<Eigen::Vector3d> position_error;    ///< p_al − p_gt [m]
  std::vector<double> position_error_norm;        ///< [m]
  std::vector<double> rotation_error;             ///< angle of R_gt^T R_al [deg] (empty without gt rotation)
  std::vector<Eigen::Vector3d> euler_error;       ///< wrap(euler_al − euler_gt), roll/pitch/yaw [deg]
};

/// Everything the evaluation computed.
struct EvaluationResult {
  EvalOptions options;
  std::string gt_format;
  std::size_t est_poses = 0;       ///< poses in the input estimate
  std::size_t gt_poses = 0;        ///< poses in the input ground truth
  double time_offset = 0.0;        ///< [s] used, t_gt = t_est + offset
  std::optional<TimeOffsetEstimate> time_offset_estimate;  ///< when estimated
  Association association;
  Alignment alignment;
  Trajectory aligned;              ///< aligned estimate, parallel to association.gt
  AteResult ate;
  DriftResult drift;
  std::vector<RpeSegment> rpe;
  PoseErrorSeries series;
  std::optional<ConsistencyResult> consistency;  ///< when a covariance was given
  std::optional<StateComparison> states;         ///< when a states.csv was given (eval_files.h)
  std::optional<CalibrationComparison> calibration;  ///< when a calibration.csv was given (eval_files.h)
  std::optional<OdometryTimeline> odometry;  ///< the final stream's source and state (odometry.csv, eval_files.h)
  /// the ground truth's measured gravity, when it was levelled by it (--level-with-imu, eval_files.h)
  std::optional<ReferenceGravity> reference_gravity;
  std::optional<SelectionFeatures> selection;  ///< selected vs ignored features (selection.csv, eval_files.h)
  std::vector<std::string> notes;  ///< choices made on the way (e.g. a signal switch), for the report
};

/// Runs the evaluation. `covariances` may be null. Errors name the failing stage.
Result<EvaluationResult> evaluateTrajectory(const Trajectory& est, const io::GroundTruth& gt,
                                            const io::CovarianceSeries* covariances, const EvalOptions& options);

}  // namespace msvio::eval
