#include "msvio/sim/scene.h"

#include <cmath>

#include "msvio/sim/random.h"

namespace msvio::sim {

std::optional<RayHit> Scene::castRay(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                     double t_min, double t_max) const {
  std::optional<RayHit> best;
  double t_best = t_max;
  for (size_t i = 0; i < rects.size(); ++i) {
    const Rect& r = rects[i];
    const Eigen::Vector3d n = r.normal();
    const double nd = n.dot(d);
    if (std::abs(nd) < 1e-12) continue;
    const double t = n.dot(r.origin - o) / nd;
    if (t <= t_min || t >= t_best) continue;
    const Eigen::Vector3d x = o + t * d - r.origin;
    const double u = r.e_u.dot(x), v = r.e_v.dot(x);
    if (u < 0 || v < 0 || u > r.size_u || v > r.size_v) continue;
    t_best = t;
    best = RayHit{t, static_cast<int>(i), u, v};
  }
  return best;
}

void addBox(Scene* scene, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
            const std::vector<int>& textures, const std::vector<bool>& skip, double brightness) {
  const Eigen::Vector3d s = hi - lo;
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY(), Z = Eigen::Vector3d::UnitZ();
  // floor, ceiling, y-, x+, y+, x- (see header). Long faces of an x-aligned box have e_u = x.
  const Rect faces[6] = {
      {lo, X, Y, s.x(), s.y(), 0, brightness, 0, 0},
      {Eigen::Vector3d(lo.x(), lo.y(), hi.z()), X, Y, s.x(), s.y(), 0, brightness, 0, 0},
      {lo, X, Z, s.x(), s.z(), 0, brightness, 0, 0},
      {Eigen::Vector3d(hi.x(), lo.y(), lo.z()), Y, Z, s.y(), s.z(), 0, brightness, 0, 0},
      {Eigen::Vector3d(lo.x(), hi.y(), lo.z()), X, Z, s.x(), s.z(), 0, brightness, 0, 0},
      {lo, Y, Z, s.y(), s.z(), 0, brightness, 0, 0}};
  for (int f = 0; f < 6; ++f) {
    if (f < static_cast<int>(skip.size()) && skip[f]) continue;
    Rect r = faces[f];
    r.texture = textures.empty() ? 0 : textures[f % textures.size()];
    scene->rects.push_back(r);
  }
}

SceneSpec::SceneSpec() {
  floor.type = "mixed";
  floor.seed_offset = 1;
  walls.type = "mixed";
  walls.seed_offset = 10;
  ceiling.type = "noise";
  ceiling.seed_offset = 2;
  ceiling.feature_scale_m = 0.15;
  clutter.type = "edges";
  clutter.size = 256;
  clutter.seed_offset = 30;
  backdrop.type = "noise";
  backdrop.texel_m = 0.1;
  backdrop.feature_scale_m = 3.0;
  backdrop.size = 512;
  backdrop.seed_offset = 40;
}

Status SceneSpec::validate() const {
  if (extra_boxes.size() % 6 != 0) return Status::Error("extra_boxes must list 6 numbers per box");
  for (size_t i = 0; i < extra_boxes.size(); i += 6) {
    for (int k = 0; k < 3; ++k) {
      if (!(extra_boxes[i + 3 + k] > extra_boxes[i + k])) {
        return Status::Errorf("extra_boxes box {}: hi must exceed lo on every axis", i / 6);
      }
    }
  }
  return Status::Ok();
}

namespace {

Result<int> makeTexture(Scene* scene, TextureSpec spec, uint64_t seed, int extra_offset,
                        const char* what) {
  spec.seed_offset += extra_offset;
  auto t = Texture::create(spec, seed);
  if (!t.ok()) return t.status().withContext(std::string("scene texture '") + what + "'");
  return scene->addTexture(std::move(t).value());
}

/// Four vertical backdrop walls at ±dist around `c`, optionally with a ground plane.
Status addBackdrop(Scene* scene, const SceneSpec& spec, const Eigen::Vector3d& c, double z0, uint64_t seed,
                   bool with_ground) {
  auto tex = makeTexture(scene, spec.backdrop, seed, 0, "backdrop");
  if (!tex.ok()) return tex.status();
  const double d = spec.backdrop_distance;
  const Eigen::Vector3d lo(c.x() - d, c.y() - d, z0 - 1.0), hi(c.x() + d, c.y() + d, z0 + 0.4 * d);
  addBox(scene, lo, hi, {*tex}, {true, true, false, false, false, false});
  if (with_ground) {
    // Ground out to the backdrop, 1 cm below the floor so that a room/hall floor wins inside.
    Rect g;
    g.origin = Eigen::Vector3d(c.x() - d, c.y() - d, z0 - 0.01);
    g.size_u = g.size_v = 2 * d;
    g.texture = *tex;
    g.brightness = 0.8;
    scene->rects.push_back(g);
  }
  return Status::Ok();
}

}  // namespace

Result<Scene> buildScene(const SceneSpec& spec, uint64_t seed) {
  Status st = validateOptions(spec);
  if (!st.ok()) return st;
  Scene scene;
  const Eigen::Vector3d lo = spec.center - 0.5 * spec.size, hi = spec.center + 0.5 * spec.size;
  const bool boxed = spec.type == "room" || spec.type == "hallway" || spec.type == "corridor";
  if (boxed) {
    std::vector<int> tex(6);
    const TextureSpec* specs[6] = {&spec.floor, &spec.ceiling, &spec.walls, &spec.walls, &spec.walls, &spec.walls};
    const char* names[6] = {"floor", "ceiling", "walls", "walls", "walls", "walls"};
    const bool open_ends = spec.type != "room";
    for (int f = 0; f < 6; ++f) {
      if (open_ends && (f == 3 || f == 5)) continue;
      auto t = makeTexture(&scene, *specs[f], seed, f, names[f]);
      if (!t.ok()) return t.status();
      tex[f] = *t;
    }
    const size_t first = scene.rects.size();
    addBox(&scene, lo, hi, tex, {false, false, false, open_ends, false, open_ends});
    // Different walls start at different texture offsets so that shared specs do not repeat.
    // Mild per-face shading (as from room lighting) so that walls meeting at a corner differ.
    const double shade[6] = {0.85, 1.05, 0.95, 0.9, 1.0, 0.92};
    for (size_t i = first, f = 0; i < scene.rects.size(); ++i, ++f) {
      scene.rects[i].tex_offset_u = 0.37 * static_cast<double>(i);
      scene.rects[i].tex_offset_v = 0.23 * static_cast<double>(i);
      scene.rects[i].brightness = shade[f % 6];
    }
    if (open_ends) {
      st = addBackdrop(&scene, spec, spec.center, lo.z(), seed, true);
      if (!st.ok()) return st;
    }
  } else if (spec.type == "outdoor" || spec.type == "boxes") {
    auto t = makeTexture(&scene, spec.floor, seed, 0, "floor");
    if (!t.ok()) return t.status();
    const double d = spec.backdrop_distance;
    Rect ground;
    ground.origin = Eigen::Vector3d(spec.center.x() - d, spec.center.y() - d, lo.z());
    ground.size_u = ground.size_v = 2 * d;
    ground.texture = *t;
    scene.rects.push_back(ground);
    st = addBackdrop(&scene, spec, spec.center, lo.z(), seed, false);
    if (!st.ok()) return st;
  }
  int n_clutter = spec.clutter_boxes;
  if (spec.type == "boxes" && n_clutter == 0) n_clutter = 20;
  if (n_clutter > 0 || !spec.extra_boxes.empty()) {
    auto t = makeTexture(&scene, spec.clutter, seed, 0, "clutter");
    if (!t.ok()) return t.status();
    Rng rng(mixSeed(seed ^ 0xB0C5ULL));
    const Eigen::Vector3d area_lo = boxed ? lo : Eigen::Vector3d(spec.center - Eigen::Vector3d(6, 6, 0));
    const Eigen::Vector3d area_hi = boxed ? hi : Eigen::Vector3d(spec.center + Eigen::Vector3d(6, 6, 0));
    for (int i = 0; i < n_clutter; ++i) {
      const Eigen::Vector3d sz(rng.uniform(0.2, 1.0) * spec.clutter_max_size,
                               rng.uniform(0.2, 1.0) * spec.clutter_max_size,
                               rng.uniform(0.2, 1.0) * spec.clutter_max_size);
      const Eigen::Vector3d p(rng.uniform(area_lo.x(), area_hi.x() - sz.x()),
                              rng.uniform(area_lo.y(), area_hi.y() - sz.y()), lo.z());
      const size_t first = scene.rects.size();
      addBox(&scene, p, p + sz, {*t}, {true}, rng.uniform(0.6, 1.0));  // no bottom face
      for (size_t k = first; k < scene.rects.size(); ++k) {
        scene.rects[k].tex_offset_u = rng.uniform(0, 1);
        scene.rects[k].tex_offset_v = rng.uniform(0, 1);
      }
    }
    for (size_t i = 0; i + 5 < spec.extra_boxes.size(); i += 6) {
      const Eigen::Vector3d b_lo(spec.extra_boxes[i], spec.extra_boxes[i + 1], spec.extra_boxes[i + 2]);
      const Eigen::Vector3d b_hi(spec.extra_boxes[i + 3], spec.extra_boxes[i + 4], spec.extra_boxes[i + 5]);
      addBox(&scene, b_lo, b_hi, {*t});
    }
  }
  return scene;
}

}  // namespace msvio::sim
