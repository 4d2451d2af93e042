#pragma once
/// @file Scene geometry for the simulator: textured planar rectangles (boxes are six of them).
///
/// A rectangle has a corner `origin`, orthonormal in-plane axes e_u, e_v and extents; surface
/// coordinates (u, v) ∈ [0, size_u] × [0, size_v] [m] address its texture (tiled). Rectangles are
/// two-sided. Builders create the environments of the scenario library: rooms and hallways (thesis
/// 6.3: 4x2x2 m hall, 4x4x2 m room), constant cross-section corridors (the degenerate tunnel of
/// 7.6.1), a ground plane with a far backdrop (outdoor), boxes and seeded clutter.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "msvio/core/status.h"
#include "msvio/sim/texture.h"

namespace msvio::sim {

struct Rect {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  ///< corner at (u, v) = (0, 0) [m]
  Eigen::Vector3d e_u = Eigen::Vector3d::UnitX();    ///< unit in-plane axis
  Eigen::Vector3d e_v = Eigen::Vector3d::UnitY();    ///< unit in-plane axis ⟂ e_u
  double size_u = 1.0;                               ///< [m]
  double size_v = 1.0;                               ///< [m]
  int texture = 0;                                   ///< index into Scene::textures
  double brightness = 1.0;                           ///< albedo multiplier (shading) [-]
  double tex_offset_u = 0.0, tex_offset_v = 0.0;     ///< texture shift [m] (decorrelates tiles)
  Eigen::Vector3d normal() const { return e_u.cross(e_v); }
};

/// Result of casting one ray.
struct RayHit {
  double range = 0.0;  ///< distance along the (unit) ray [m]
  int rect = -1;       ///< index of the rectangle hit
  double u = 0.0, v = 0.0;  ///< surface coordinates [m]
};

/// A set of rectangles and their textures.
struct Scene {
  std::vector<Rect> rects;
  std::vector<Texture> textures;

  /// Adds a texture and returns its index.
  int addTexture(Texture t) {
    textures.push_back(std::move(t));
    return static_cast<int>(textures.size()) - 1;
  }
  /// Nearest hit of the ray o + t d (d unit, t in (t_min, t_max)), if any.
  std::optional<RayHit> castRay(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                double t_min = 1e-6, double t_max = 1e9) const;
};

/// Axis-aligned box [lo, hi] as six rectangles; each face gets one of `textures` in turn
/// (order: floor z-, ceiling z+, walls y-, x+, y+, x-). `skip` lists faces to leave out (same
/// order), e.g. the open ends of a hallway.
void addBox(Scene* scene, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
            const std::vector<int>& textures, const std::vector<bool>& skip = {},
            double brightness = 1.0);

/// One scenario-level scene description (scenario key `scene`).
struct SceneSpec {
  /// room (closed box), hallway (box without its two end walls + far backdrop), corridor
  /// (long tunnel, stripe textures: visually degenerate along its axis), outdoor (ground plane +
  /// backdrop), boxes (ground + clutter only), empty (only `extra` boxes).
  std::string type = "room";
  Eigen::Vector3d size = Eigen::Vector3d(4.0, 4.0, 2.0);   ///< room/hall/corridor extents [m]
  Eigen::Vector3d center = Eigen::Vector3d(0.0, 0.0, 1.0); ///< centre of the box [m]
  double backdrop_distance = 50.0;  ///< outdoor / hallway: distance of the far walls [m]
  int clutter_boxes = 0;            ///< random boxes on the floor
  double clutter_max_size = 0.6;    ///< [m]
  std::vector<double> extra_boxes;  ///< flat list of boxes: lo_x, lo_y, lo_z, hi_x, hi_y, hi_z, ...
  TextureSpec floor;                ///< floor / ground texture
  TextureSpec walls;                ///< wall texture (each wall gets a different seed)
  TextureSpec ceiling;              ///< ceiling texture
  TextureSpec clutter;              ///< texture of boxes
  TextureSpec backdrop;             ///< far backdrop texture

  SceneSpec();
  template <class V>
  void visitFields(V& v) {
    v("type", type, "[-] environment kind",
      Constraint::oneOf({"room", "hallway", "corridor", "outdoor", "boxes", "empty"}));
    v("size", size, "[m] extents of the room/hall/corridor (x, y, z)", Constraint::positive());
    v("center", center, "[m] centre of the room/hall/corridor box");
    v("backdrop_distance", backdrop_distance, "[m] distance of the far backdrop", Constraint::positive());
    v("clutter_boxes", clutter_boxes, "[-] number of random boxes on the floor", Constraint::range(0, 500));
    v("clutter_max_size", clutter_max_size, "[m] largest clutter box edge", Constraint::positive());
    v("extra_boxes", extra_boxes, "[m] boxes lo_x, lo_y, lo_z, hi_x, hi_y, hi_z, ...");
    v.section("floor", floor, "floor / ground texture");
    v.section("walls", walls, "wall texture");
    v.section("ceiling", ceiling, "ceiling texture");
    v.section("clutter", clutter, "box texture");
    v.section("backdrop", backdrop, "far backdrop texture");
  }
  Status validate() const;
};

/// Builds the scene (textures generated from `seed`).
Result<Scene> buildScene(const SceneSpec& spec, uint64_t seed);

}  // namespace msvio::sim
