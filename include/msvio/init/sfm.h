#pragma once
/// @file Vision-only structure from motion over an initialization window (thesis 3.7.1).
///
/// Given the normalized-plane observations of tracked features in n keyframes of one camera:
///  1. pick the oldest keyframe l with enough correspondences and parallax to the newest one;
///  2. 5-point relative pose (essential matrix in RANSAC, cheirality-checked decomposition) [80];
///  3. keyframe l := identity, newest := the relative pose; triangulate their common features;
///     perspective-n-point for the other keyframes, triangulating more features as poses appear;
///  4. bundle adjustment (3.210)-(3.213) over all poses and landmarks; accept only if the final
///     RMS reprojection error is below a threshold (3.7.1, last paragraph).
/// The result is up to scale, in the camera frame of keyframe l.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "msvio/core/params.h"
#include "msvio/core/pose.h"
#include "msvio/core/status.h"

namespace msvio {

struct SfmOptions {
  int min_correspondences = 30;     ///< features shared by keyframe l and the newest [-]
  double min_parallax_px = 20.0;    ///< mean parallax between keyframe l and the newest [px]
  int min_inliers = 20;             ///< essential-matrix RANSAC inliers required [-]
  double ransac_threshold_px = 1.0; ///< RANSAC inlier threshold [px]
  double ransac_confidence = 0.999; ///< [-]
  double max_reprojection_px = 3.0; ///< a triangulated point with a larger error is dropped [px]
  double min_triangulation_angle_deg = 1.0;  ///< [deg] smaller ray angles give unreliable depth
  int min_pnp_points = 12;          ///< points required to solve a keyframe's pose by PnP [-]
  double max_ba_rms_px = 1.5;       ///< accept the window if the BA RMS error is below [px]
  int ba_max_iterations = 50;       ///< [-]
  int seed = 42;                    ///< RANSAC seed (offline runs are deterministic)

  template <class V>
  void visitFields(V& v) {
    v("min_correspondences", min_correspondences, "[-] features shared with the newest keyframe",
      Constraint::range(8, 10000));
    v("min_parallax_px", min_parallax_px, "[px] mean parallax to the newest keyframe", Constraint::positive());
    v("min_inliers", min_inliers, "[-] essential-matrix RANSAC inliers required", Constraint::range(5, 10000));
    v("ransac_threshold_px", ransac_threshold_px, "[px] RANSAC inlier threshold", Constraint::positive());
    v("ransac_confidence", ransac_confidence, "[-] RANSAC confidence", Constraint::range(0.5, 0.999999));
    v("max_reprojection_px", max_reprojection_px, "[px] triangulated points above are dropped",
      Constraint::positive());
    v("min_triangulation_angle_deg", min_triangulation_angle_deg, "[deg] minimum ray angle for triangulation",
      Constraint::nonNegative());
    v("min_pnp_points", min_pnp_points, "[-] points needed for PnP", Constraint::range(6, 10000));
    v("max_ba_rms_px", max_ba_rms_px, "[px] acceptance threshold on the final BA RMS error",
      Constraint::positive());
    v("ba_max_iterations", ba_max_iterations, "[-] bundle adjustment iterations", Constraint::range(1, 1000));
    v("seed", seed, "[-] RANSAC seed", Constraint::nonNegative());
  }
};

/// One keyframe's observations: feature id → undistorted normalized-plane point (x/z, y/z).
struct SfmFrame {
  std::map<int64_t, Eigen::Vector2d> features;
};

struct SfmResult {
  int reference_index = -1;          ///< l: the keyframe whose camera frame is the SfM frame
  std::vector<Pose> T_lc;            ///< camera pose of each keyframe in the SfM frame (scaled)
  std::map<int64_t, Eigen::Vector3d> landmarks;  ///< triangulated points in the SfM frame
  double rms_px = 0.0;               ///< final BA RMS reprojection error [px]
};

/// Runs 3.7.1 on `frames` (oldest first). `focal_px` converts pixel thresholds to the
/// normalized plane. Fails with the reason (too few correspondences, parallax, RANSAC, PnP, BA).
Result<SfmResult> solveSfm(const std::vector<SfmFrame>& frames, double focal_px, const SfmOptions& options);

/// Linear (DLT) two-view triangulation of normalized observations x0, x1 with camera poses
/// T_wc0, T_wc1. Returns the world point, or nullopt-like failure via Result if ill-posed.
Result<Eigen::Vector3d> triangulateTwoView(const Pose& T_wc0, const Pose& T_wc1, const Eigen::Vector2d& x0,
                                           const Eigen::Vector2d& x1);

}  // namespace msvio
