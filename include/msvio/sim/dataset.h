#pragma once
/// @file Writes a complete simulated dataset for a Scenario (what `msvio sim` runs).
///
/// Output folder DIR:
///   DIR/mav0/...              EuRoC/ASL layout (io/euroc_writer.h): camN, depthN, imu0, range0,
///                             state_groundtruth_estimate0 (at the IMU rate)
///   DIR/groundtruth.tum       the same body poses in TUM format (t [s] x y z qx qy qz qw)
///   DIR/landmarks.csv         "#id,x [m],y [m],z [m]" world points on the scene's surfaces
///   DIR/observations.csv      "#timestamp [ns],cam_id,landmark_id,u [px],v [px],depth [m]": every
///                             landmark visible (in front, inside the image, unmasked, not occluded,
///                             within landmarks.max_range) in every camera frame; the stamp is the
///                             frame's stamp in data.csv (camera clock), depth is z in the camera frame.
///   DIR/scenario.yaml         the effective scenario options (dumpOptions)
/// Timing: trajectory time τ = 0 is stamp time_origin_ns in the IMU clock. Camera i triggers at
/// τ_k = phase_s + k / rate_hz (IMU clock) and its stamp is written in its own clock,
/// t_cam = t_imu − time_offset_ns (so the reader's t_imu = t_cam + time_offset_ns gives the exposure
/// time back). Deterministic: the same scenario and seed give byte-identical files.

#include <string>
#include <vector>

#include "msvio/core/status.h"
#include "msvio/sim/scenario.h"

namespace msvio::sim {

/// Counts of what was written.
struct SimDatasetStats {
  std::vector<int> frames;  ///< per camera
  int imu_samples = 0;
  int depth_frames = 0;
  int range_samples = 0;
  int landmarks = 0;
  long long observations = 0;
  double duration_s = 0.0;
};

/// Renders and writes the dataset of `scenario` into `out_dir` (created if missing). With
/// `async_write` the PNGs are encoded and written on a second thread while the next frame renders
/// (about 2x faster on two free cores); the files are byte-identical either way.
Result<SimDatasetStats> writeSimDataset(const Scenario& scenario, const std::string& out_dir,
                                        bool async_write = true);

/// Depth-sensor model applied to an exact z-depth image [m] (CV_32F, 0 = nothing): range limits,
/// noise σ = noise_coeff·z², holes at depth discontinuities and at random pixels; output CV_16UC1
/// in units of scale_m, 0 = no return. Deterministic for `seed`.
void depthSensorModel(const cv::Mat& depth_m, const DepthSpec& spec, uint64_t seed, cv::Mat* depth16);

}  // namespace msvio::sim
