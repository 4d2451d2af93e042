#pragma once
/// @file Procedural and image textures with mip-maps for the simulator's renderer.
///
/// A texture is a square, power-of-two grey image (albedo in [0, 1]) that tiles the plane with
/// wrap-around addressing, plus its mip pyramid (2x2 box filter per level). `texel_m` is the size
/// of one level-0 texel on the surface [m]. Lookups are trilinear: the mip level follows the
/// footprint of a pixel on the surface, so distant or oblique surfaces are low-pass filtered
/// instead of aliasing (KLT trackers latch onto aliasing patterns that move wrongly).
/// Generation is seeded and deterministic (sim/random.h).

#include <cstdint>
#include <string>
#include <vector>

#include "msvio/core/params.h"
#include "msvio/core/status.h"

namespace msvio::sim {

/// What a texture looks like (scenario key `texture`).
struct TextureSpec {
  /// noise (multi-scale value noise), blobs, edges (random rectangles), checker, stripes,
  /// low_texture (faint noise), mixed (noise + blobs + edges: the default), uniform, markers,
  /// image (loaded from `file`).
  std::string type = "mixed";
  double texel_m = 0.005;       ///< size of one texel on the surface [m]
  int size = 1024;              ///< texture side [texels], a power of two (image: resized)
  double contrast = 1.0;        ///< scales deviations from `mean` [-]
  double mean = 0.5;            ///< mean albedo [0..1]
  double feature_scale_m = 0.1; ///< typical size of blobs/rectangles/noise cells, stripe or checker period [m]
  double stripe_angle = 0.0;    ///< stripes: direction of constant intensity in the surface's (u, v) plane [rad]
  std::string file;             ///< image: path of a grey or colour image
  std::vector<double> markers;  ///< markers: flat list u0, v0, u1, v1, ... of disc centres [m]
  double marker_radius_m = 0.01;///< markers: disc radius [m]
  int seed_offset = 0;          ///< added to the scene seed (different walls look different)

  template <class V>
  void visitFields(V& v) {
    v("type", type, "[-] texture kind",
      Constraint::oneOf({"noise", "blobs", "edges", "checker", "stripes", "low_texture", "mixed",
                         "uniform", "markers", "image"}));
    v("texel_m", texel_m, "[m] texel size on the surface", Constraint::positive());
    v("size", size, "[texels] side of the (square, power-of-two) texture", Constraint::range(16, 8192));
    v("contrast", contrast, "[-] contrast multiplier", Constraint::nonNegative());
    v("mean", mean, "[-] mean albedo", Constraint::range(0.0, 1.0));
    v("feature_scale_m", feature_scale_m, "[m] typical feature size / pattern period", Constraint::positive());
    v("stripe_angle", stripe_angle, "[rad] stripes: direction of constant intensity");
    v("file", file, "[path] image texture file (type image)");
    v("markers", markers, "[m] markers: disc centres u0, v0, u1, v1, ...");
    v("marker_radius_m", marker_radius_m, "[m] markers: disc radius", Constraint::positive());
    v("seed_offset", seed_offset, "[-] added to the scene seed");
  }
  Status validate() const;
};

class Texture {
 public:
  /// Generates the texture described by `spec` with `seed`; fails for a bad spec or image file.
  static Result<Texture> create(const TextureSpec& spec, uint64_t seed);
  /// From a level-0 image (size×size, row-major, values in [0, 1]); size must be a power of two.
  static Texture fromImage(std::vector<float> level0, int size, double texel_m);

  /// Trilinear lookup at surface coordinates (u, v) [m]; `footprint_m` is the pixel's footprint
  /// on the surface [m] (selects the mip level).
  float sample(float u_m, float v_m, float footprint_m) const;
  /// Bilinear lookup in level `level`.
  float sampleLevel(float u_m, float v_m, int level) const;

  int size() const { return size_; }
  int levels() const { return static_cast<int>(q_levels_.size()); }
  double texelM() const { return texel_m_; }

  /// Raw access for the renderer's vectorized sampler: level `l` (side n = size >> l) is an
  /// (n + 1)² row-major array of 16-bit albedo (65535 = 1) whose last row and column repeat the
  /// first (wrap-around padding), `levelScale(l)` its texels per metre.
  const uint16_t* levelData(int l) const { return q_levels_[static_cast<size_t>(l)].data(); }
  int log2Size() const { return log2_size_; }
  float levelScale(int l) const { return level_scale_[l]; }
  float invTexel() const { return inv_texel_; }

 private:
  std::vector<std::vector<float>> levels_;      ///< float pyramid, only while building
  std::vector<std::vector<uint16_t>> q_levels_; ///< 16-bit pyramid used by lookups; level l: side size_ >> l, padded (see levelData)
  int size_ = 0;
  int log2_size_ = 0;
  double texel_m_ = 0.005;
  float inv_texel_ = 200.0f;
  static constexpr int kMaxLevels = 16;  ///< sizes up to 2^15 (the spec allows 8192)
  float level_scale_[kMaxLevels] = {};   ///< texels per metre at each level
};

}  // namespace msvio::sim
