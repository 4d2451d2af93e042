#pragma once
/// @file The online calibration of `msvio run` (calibration.csv: per keyframe and camera the
/// extrinsic T_bc and the time offset with their σ, thesis App. E.1, E.2) against a known
/// calibration — the simulator's camN/sensor_truth.yaml (issue 12, "full-state output").
///
/// Errors per keyframe, in the frames of the σ the file gives (docs/formats.md):
///   translation  e_p = R_biᵀ (p_bc,est − p_bc,true) [m]: the δp of p_ic + δp, in the IMU frame
///                (R_bi: imu0's T_BS rotation; the identity when the IMU is the body frame);
///   rotation     e_θ = Log(R_bc,trueᵀ R_bc,est) [rad], i.e. q_est = q_true ⊗ Exp(e_θ): about the
///                camera's axes, the right perturbation of the estimator's manifold (docs/backend.md;
///                the same for T_bc and T_ic, since R_bc = R_bi R_ic);
///   time offset  e_d = d_est − d_true [s] (t_imu = t_cam + d).
/// NEES per keyframe and block (H.5 with a diagonal covariance: calibration.csv has no cross
/// terms): ε = Σ_k (e_k / σ_k)², 3 DOF for p and θ, 1 for d; a block whose σ is 0 (not estimated)
/// or NaN at a keyframe has no NEES there, its error is still reported.

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "msvio/core/pose.h"
#include "msvio/core/status.h"
#include "msvio/eval/consistency.h"
#include "msvio/io/trajectory_io.h"

namespace msvio::eval {

/// The calibration one camera's estimate is compared with.
struct CalibrationTruth {
  std::string camera;
  Pose T_bc;                  ///< camera in the body frame (sensor.yaml's T_BS)
  double time_offset_s = 0.0;  ///< [s] t_imu = t_cam + offset
  std::string source;         ///< the file it was read from
  bool nominal = false;       ///< sensor.yaml's nominal calibration, not a truth (no sensor_truth.yaml)
};

/// One block (p, θ or d) of one camera, per keyframe of calibration.csv.
struct CalibrationBlock {
  int dof = 0;                         ///< 3 (p, θ) or 1 (d: the x entry only)
  std::vector<Eigen::Vector3d> error;  ///< estimate − truth (see the file comment) [m | rad | s]
  std::vector<Eigen::Vector3d> sigma;  ///< the file's σ (0: not estimated, NaN: none)
  Eigen::Vector3d rmse = Eigen::Vector3d::Zero();         ///< per axis, over every keyframe
  Eigen::Vector3d final_error = Eigen::Vector3d::Zero();  ///< at the last keyframe
  Eigen::Vector3d final_sigma = Eigen::Vector3d::Zero();  ///< at the last keyframe
  /// final_error / final_sigma per axis, NaN where that σ is not positive.
  Eigen::Vector3d final_normalized = Eigen::Vector3d::Constant(std::nan(""));
  /// Per keyframe (NaN where not estimated); count 0 when the block was never estimated.
  NeesResult nees;
  bool estimated() const { return nees.count > 0; }
};

/// One camera's online calibration against its truth.
struct CameraCalibrationComparison {
  CalibrationTruth truth;        ///< truth.camera names the camera
  std::vector<double> t;         ///< [s] since the first row of calibration.csv (any camera)
  CalibrationBlock translation;  ///< e_p [m], IMU frame
  CalibrationBlock rotation;     ///< e_θ [rad], camera axes
  CalibrationBlock time_offset;  ///< e_d [s]
};

/// Every camera of calibration.csv that has a truth.
struct CalibrationComparison {
  std::string csv_path;
  std::vector<CameraCalibrationComparison> cameras;
  std::vector<std::string> notes;  ///< cameras left out, nominal truths, the IMU frame used
};

/// Compares the rows of `truth.camera` in `rows` (all of calibration.csv) with `truth`; R_bi is
/// the IMU frame's rotation in the body frame (see the file comment), `confidence` that of the
/// χ² bounds. Error when the camera has no row.
Result<CameraCalibrationComparison> compareCameraCalibration(const std::vector<io::StampedCalibration>& rows,
                                                             const CalibrationTruth& truth,
                                                             const Eigen::Matrix3d& R_bi, double confidence);

/// What `msvio eval --calibration ...` names.
struct CalibrationInputs {
  std::string csv_path;  ///< msvio run's calibration.csv; empty: no calibration comparison
  /// "[CAMERA=]PATH" of a camera sensor.yaml holding the truth. Without CAMERA= the camera is the
  /// file's folder name (mav0/cam1/sensor_truth.yaml: cam1), or the only camera of the csv.
  std::vector<std::string> truth_files;
  /// A dataset (or its mav0/): mav0/<camera>/sensor_truth.yaml for each camera without a truth
  /// file, else that camera's sensor.yaml (nominal, with a note); mav0/imu0/sensor.yaml's T_BS
  /// gives R_bi. Empty: R_bi = identity, and only the truth files count.
  std::string dataset_path;
};

/// Reads calibration.csv and the truths and compares every camera that has one (a camera
/// without is left out with a note). Errors name the file (reader, YAML file:line), a truth
/// file whose camera is not in the csv, no truth at all. Skipped csv rows go to *read_warnings.
Result<CalibrationComparison> compareCalibrationFiles(const CalibrationInputs& inputs, double confidence,
                                                      std::vector<std::string>* read_warnings = nullptr);

}  // namespace msvio::eval
