#pragma once
/// @file Ray-casting renderer: 8-bit grey images (and exact depth) of a Scene.
///
/// Each camera precomputes a bearing table b(u, v) = Camera::unprojectBearing(u, v) for every
/// pixel (and sub-pixel sample when supersampling), so lens distortion is exact by construction:
/// a world point X projects with the written calibration to the pixel whose ray hits X. Pixel
/// centres are at integer coordinates (OpenCV convention, as in sensors/camera.h). Per ray the
/// nearest rectangle hit is found among the scene's rectangles, transformed into the camera frame
/// once per frame and culled per 16x16-pixel tile against the tile's bearing cone (sphere and
/// plane-side tests) and the tile's bounding pyramid (corner tests); the inner loop tests 4 rays
/// at a time branch-free (SSE2). The texture is sampled trilinearly with a mip level from the
/// pixel's footprint on the surface (range × pixel angle / |cos incidence|), 4 rays at a time:
/// for 4 neighbouring rays on the same surface the two mip levels are shared (the lower one from
/// the smallest footprint) and the blend weight is per ray, clamped to [0, 1].
/// Image formation: I = black_level + gain(t) · white_dn · albedo · vignette + noise, rounded and
/// clamped to [0, 255]; motion blur averages sub-frame renders over the exposure time; masked
/// pixels are 0. Rendering a frame allocates nothing once the output images exist.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "msvio/core/params.h"
#include "msvio/core/pose.h"
#include "msvio/sensors/camera.h"
#include "msvio/sim/scene.h"

namespace msvio::sim {

struct RenderOptions {
  double white_dn = 220.0;      ///< grey level of albedo 1 at gain 1 [DN]
  double black_level = 4.0;     ///< offset [DN]
  double gain = 1.0;            ///< base exposure/brightness gain [-]
  /// Scheduled brightness changes: flat list t0, g0, t1, g1, ... [s, -]; from t_k on the gain is
  /// gain · g_k (step change, e.g. lights off at 25 s: [25.0, 0.08]).
  std::vector<double> exposure_schedule;
  double noise_sigma = 1.0;     ///< image noise standard deviation [DN]
  double vignetting = 0.0;      ///< 0 = none; 1 = full cos^4 fall-off [-]
  double exposure_s = 0.004;    ///< exposure time [s] (motion blur window)
  int motion_blur_samples = 1;  ///< sub-frame renders averaged over the exposure (1 = off)
  int supersample = 1;          ///< N: N×N rays per pixel (1 = one ray, texture mip filtering only)
  std::vector<double> mask_rects;  ///< masked pixel rectangles x0, y0, x1, y1, ... [px, inclusive]
  std::string mask_file;        ///< optional mask image (same size; 0 = masked)
  double background = 0.0;      ///< albedo where no surface is hit [-]

  template <class V>
  void visitFields(V& v) {
    v("white_dn", white_dn, "[DN] grey level of albedo 1 at gain 1", Constraint::positive());
    v("black_level", black_level, "[DN] black offset", Constraint::range(0, 255));
    v("gain", gain, "[-] brightness gain", Constraint::nonNegative());
    v("exposure_schedule", exposure_schedule, "[s, -] pairs t, gain factor (step changes)");
    v("noise_sigma", noise_sigma, "[DN] image noise standard deviation", Constraint::range(0.0, 255.0));
    v("vignetting", vignetting, "[-] cos^4 vignetting strength", Constraint::range(0, 1));
    v("exposure_s", exposure_s, "[s] exposure time (motion blur window)", Constraint::nonNegative());
    v("motion_blur_samples", motion_blur_samples, "[-] sub-frames averaged (1 = no blur)", Constraint::range(1, 32));
    v("supersample", supersample, "[-] N×N rays per pixel", Constraint::range(1, 4));
    v("mask_rects", mask_rects, "[px] masked rectangles x0, y0, x1, y1, ...");
    v("mask_file", mask_file, "[path] mask image, 0 = masked");
    v("background", background, "[-] albedo where no surface is hit", Constraint::range(0, 1));
  }
  Status validate() const;
  /// Gain at time t [s], schedule applied.
  double gainAt(double t) const;
};

class CameraRenderer {
 public:
  static Result<CameraRenderer> create(const CameraCalibration& calib, const RenderOptions& opts);

  /// Renders one image. `T_wc` holds the camera pose at each motion-blur sub-frame (size
  /// opts.motion_blur_samples; the middle one is the frame's own time) — see subframeTimes().
  /// `gain` is gainAt(t); `noise_seed` seeds the image noise. If `depth_m` is not null it receives
  /// the exact z-depth [m] (CV_32F, 0 where nothing is hit or masked) from the middle sub-frame.
  void render(const Scene& scene, const std::vector<Pose>& T_wc, double gain, uint64_t noise_seed,
              cv::Mat* image, cv::Mat* depth_m = nullptr);

  /// Sub-frame times around frame time t [s] for motion blur: uniform over the exposure.
  std::vector<double> subframeTimes(double t) const;

  const Camera& camera() const { return camera_; }
  /// False where the pixel is masked or has no valid bearing.
  bool visible(int x, int y) const {
    return x >= 0 && y >= 0 && x < w_ && y < h_ && mask_[static_cast<size_t>(y) * w_ + x] != 0;
  }
  const RenderOptions& options() const { return opts_; }

 private:
  CameraRenderer(const Camera& cam, const RenderOptions& opts) : camera_(cam), opts_(opts) {}
  /// Accumulates one pass into accum_ (albedo sums); writes depth_ when `with_depth`.
  void pass(const Scene& scene, const Pose& T_wc, bool with_depth);


 public:
  /// Per-frame rectangle parameters in the camera frame (see renderer.cpp).
  struct RectC {
    float nx, ny, nz, k;
    float ux, uy, uz, u0;
    float vx, vy, vz, v0;
    float su, sv, tu, tv;
    float brightness;
    const Texture* tex;
    Eigen::Vector3f centre;  ///< rectangle centre in the camera frame [m]
    float radius;            ///< half diagonal [m]
    float inv_dist;          ///< 1 / |centre|
    float sin_beta, cos_beta, beta;  ///< angular radius β of the bounding sphere (sin β = radius / |centre|)
    float corner[4][3];      ///< the four corners in the camera frame [m] (tile frustum culling)
  };
  /// A 16x16-pixel tile: its samples' bearing cone (for culling rectangles per frame).
  struct Tile {
    int x0, y0;               ///< top-left pixel
    Eigen::Vector3f axis;     ///< unit cone axis
    float half_angle;         ///< cone half-angle [rad] (0 rays: negative)
    float cos_t, sin_t;       ///< cos / sin of half_angle
    /// Side planes through the centre of projection of a pyramid that contains all of the tile's
    /// rays: a ray b of the tile has plane[k] · b <= 0 (all zero: no pyramid, wide-angle tile).
    float plane[4][3];
  };
  static constexpr int kTile = 16;

 private:
  Camera camera_;
  RenderOptions opts_;
  int w_ = 0, h_ = 0, ss_ = 1;
  int tile_samples_ = 0;             ///< samples per tile = kTile² · ss²
  std::vector<Tile> tiles_;
  std::vector<float> bx_, by_, bz_;  ///< bearing table, tile-major: tile, pixel in tile, sub-sample
  std::vector<float> pix_angle_;     ///< angular pixel size per sample [rad] (/ supersample)
  std::vector<int> sample_pixel_;    ///< pixel index of each sample (-1: padding outside the image)
  std::vector<float> vignette_;      ///< per-pixel gain
  std::vector<uint8_t> mask_;        ///< 1 = visible
  std::vector<float> accum_;         ///< albedo sums
  std::vector<float> depth_;         ///< z-depth of the middle pass [m]
  std::vector<RectC> rects_;
  std::vector<int> tile_rects_;      ///< per-frame scratch: rectangles that may hit a tile
  std::vector<float> best_t_, best_u_, best_v_, best_nb_, shade_;  ///< per-tile scratch
  std::vector<int> best_id_;
};

}  // namespace msvio::sim
