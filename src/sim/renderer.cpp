#include "msvio/sim/renderer.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>

#include <opencv2/imgcodecs.hpp>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace msvio::sim {
namespace {

/// xorshift64* — a tiny, fast, fully specified generator for per-pixel image noise.
struct FastRng {
  uint64_t s;
  uint64_t next() {
    s ^= s >> 12;
    s ^= s << 25;
    s ^= s >> 27;
    return s * 2685821657736338717ULL;
  }
  /// Approximately N(0, 1): Irwin-Hall sum of four 16-bit uniforms, rescaled (variance exact,
  /// tails bounded at ±3.46σ, which is fine for sensor read noise).
  float normal() {
    const uint64_t r = next();
    const float s4 = static_cast<float>((r & 0xFFFF) + ((r >> 16) & 0xFFFF) + ((r >> 32) & 0xFFFF) + (r >> 48));
    constexpr float kInv = 1.0f / 65536.0f;
    return (s4 * kInv - 2.0f) * 1.7320508f;
  }
};

}  // namespace

Status RenderOptions::validate() const {
  if (exposure_schedule.size() % 2 != 0) return Status::Error("exposure_schedule must list t, gain pairs");
  for (size_t i = 2; i < exposure_schedule.size(); i += 2) {
    if (!(exposure_schedule[i] > exposure_schedule[i - 2])) {
      return Status::Error("exposure_schedule times must increase");
    }
  }
  if (mask_rects.size() % 4 != 0) return Status::Error("mask_rects must list x0, y0, x1, y1 per rectangle");
  return Status::Ok();
}

double RenderOptions::gainAt(double t) const {
  double g = gain;
  for (size_t i = 0; i + 1 < exposure_schedule.size(); i += 2) {
    if (t >= exposure_schedule[i]) g = gain * exposure_schedule[i + 1];
  }
  return g;
}

Result<CameraRenderer> CameraRenderer::create(const CameraCalibration& calib, const RenderOptions& opts) {
  Status st = validateOptions(opts);
  if (!st.ok()) return st;
  auto cam = Camera::create(calib);
  if (!cam.ok()) return cam.status();
  CameraRenderer r(*cam, opts);
  r.w_ = calib.width;
  r.h_ = calib.height;
  r.ss_ = opts.supersample;
  const int ss = r.ss_;
  const int ss2 = ss * ss;
  const size_t np = static_cast<size_t>(r.w_) * r.h_;
  const int tiles_x = (r.w_ + kTile - 1) / kTile, tiles_y = (r.h_ + kTile - 1) / kTile;
  r.tile_samples_ = kTile * kTile * ss2;
  const size_t ns = static_cast<size_t>(tiles_x) * tiles_y * r.tile_samples_;
  r.bx_.assign(ns, 0.0f);
  r.by_.assign(ns, 0.0f);
  r.bz_.assign(ns, 0.0f);
  r.pix_angle_.assign(ns, 0.0f);
  r.sample_pixel_.assign(ns, -1);
  r.vignette_.resize(np);
  r.mask_.assign(np, 1);
  r.accum_.resize(np);
  r.depth_.resize(np);
  r.best_t_.resize(r.tile_samples_);
  r.best_u_.resize(r.tile_samples_);
  r.best_v_.resize(r.tile_samples_);
  r.best_nb_.resize(r.tile_samples_);
  r.best_id_.resize(r.tile_samples_);
  const Camera& c = r.camera_;
  auto bearing = [&](double u, double v) {
    const auto b = c.unprojectBearing(Eigen::Vector2d(u, v));
    return b ? Eigen::Vector3d(b->normalized()) : Eigen::Vector3d::Zero();
  };
  std::vector<float> angle(np);
  for (int y = 0; y < r.h_; ++y) {
    for (int x = 0; x < r.w_; ++x) {
      const size_t p = static_cast<size_t>(y) * r.w_ + x;
      // Angular size: the larger of the horizontal and vertical angle spanned by the pixel.
      const Eigen::Vector3d l = bearing(x - 0.5, y), rr = bearing(x + 0.5, y);
      const Eigen::Vector3d t = bearing(x, y - 0.5), bo = bearing(x, y + 0.5);
      double a = 0.0;
      if (l.squaredNorm() > 0 && rr.squaredNorm() > 0) a = std::max(a, std::atan2(l.cross(rr).norm(), l.dot(rr)));
      if (t.squaredNorm() > 0 && bo.squaredNorm() > 0) a = std::max(a, std::atan2(t.cross(bo).norm(), t.dot(bo)));
      angle[p] = static_cast<float>(a / ss);
      const Eigen::Vector3d b0 = bearing(x, y);
      const double cz = std::max(0.0, b0.z());
      r.vignette_[p] = static_cast<float>(1.0 - opts.vignetting * (1.0 - cz * cz * cz * cz));
      if (b0.squaredNorm() == 0) r.mask_[p] = 0;
    }
  }
  for (int ty = 0; ty < tiles_y; ++ty) {
    for (int tx = 0; tx < tiles_x; ++tx) {
      const size_t tile = static_cast<size_t>(ty) * tiles_x + tx;
      Tile T{tx * kTile, ty * kTile, Eigen::Vector3f::Zero(), -1.0f};
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (int py = 0; py < kTile; ++py) {
        for (int px = 0; px < kTile; ++px) {
          const int x = T.x0 + px, y = T.y0 + py;
          if (x >= r.w_ || y >= r.h_) continue;
          for (int sy = 0; sy < ss; ++sy) {
            for (int sx = 0; sx < ss; ++sx) {
              const Eigen::Vector3d b = bearing(x + (sx + 0.5) / ss - 0.5, y + (sy + 0.5) / ss - 0.5);
              const size_t i = tile * r.tile_samples_ + static_cast<size_t>((py * kTile + px) * ss2 + sy * ss + sx);
              r.bx_[i] = static_cast<float>(b.x());
              r.by_[i] = static_cast<float>(b.y());
              r.bz_[i] = static_cast<float>(b.z());
              r.sample_pixel_[i] = y * r.w_ + x;
              r.pix_angle_[i] = angle[static_cast<size_t>(y) * r.w_ + x];
              sum += b;
            }
          }
        }
      }
      if (sum.norm() > 0) {
        const Eigen::Vector3d axis = sum.normalized();
        double max_angle = 0.0;
        for (int i = 0; i < r.tile_samples_; ++i) {
          const size_t k = tile * r.tile_samples_ + i;
          const Eigen::Vector3d b(r.bx_[k], r.by_[k], r.bz_[k]);
          if (b.squaredNorm() == 0) continue;
          max_angle = std::max(max_angle, std::atan2(axis.cross(b).norm(), axis.dot(b)));
        }
        T.axis = axis.cast<float>();
        T.half_angle = static_cast<float>(max_angle + 1e-3);  // margin for float rounding
      }
      r.tiles_.push_back(T);
    }
  }
  for (size_t i = 0; i + 3 < opts.mask_rects.size(); i += 4) {
    const int x0 = std::max(0, static_cast<int>(opts.mask_rects[i]));
    const int y0 = std::max(0, static_cast<int>(opts.mask_rects[i + 1]));
    const int x1 = std::min(r.w_ - 1, static_cast<int>(opts.mask_rects[i + 2]));
    const int y1 = std::min(r.h_ - 1, static_cast<int>(opts.mask_rects[i + 3]));
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) r.mask_[static_cast<size_t>(y) * r.w_ + x] = 0;
    }
  }
  if (!opts.mask_file.empty()) {
    const cv::Mat m = cv::imread(opts.mask_file, cv::IMREAD_GRAYSCALE);
    if (m.empty()) return Status::Errorf("cannot read mask image '{}'", opts.mask_file);
    if (m.cols != r.w_ || m.rows != r.h_) {
      return Status::Errorf("mask image '{}' is {}x{}, camera is {}x{}", opts.mask_file, m.cols, m.rows,
                            r.w_, r.h_);
    }
    for (int y = 0; y < r.h_; ++y) {
      for (int x = 0; x < r.w_; ++x) {
        if (m.at<uint8_t>(y, x) == 0) r.mask_[static_cast<size_t>(y) * r.w_ + x] = 0;
      }
    }
  }
  return r;
}

std::vector<double> CameraRenderer::subframeTimes(double t) const {
  const int n = opts_.motion_blur_samples;
  std::vector<double> ts(n, t);
  if (n > 1) {
    for (int i = 0; i < n; ++i) ts[i] = t + opts_.exposure_s * ((i + 0.5) / n - 0.5);
  }
  return ts;
}


namespace {

/// Nearest-hit update of `n` rays (n % 4 == 0) against one rectangle: where the ray hits the
/// rectangle in front of the camera and closer than the current best, the best hit is replaced.
/// Explicit SSE2 (x86-64 baseline): GCC does not if-convert the scalar form of this loop.
void intersectTile(const CameraRenderer::RectC& r, int id, int n, const float* bx, const float* by,
                   const float* bz, float* bt, float* bu, float* bv, float* bnb, int* bid) {
#if defined(__SSE2__)
  const __m128 nx = _mm_set1_ps(r.nx), ny = _mm_set1_ps(r.ny), nz = _mm_set1_ps(r.nz), k = _mm_set1_ps(r.k);
  const __m128 ux = _mm_set1_ps(r.ux), uy = _mm_set1_ps(r.uy), uz = _mm_set1_ps(r.uz), u0 = _mm_set1_ps(r.u0);
  const __m128 vx = _mm_set1_ps(r.vx), vy = _mm_set1_ps(r.vy), vz = _mm_set1_ps(r.vz), v0 = _mm_set1_ps(r.v0);
  const __m128 su = _mm_set1_ps(r.su), sv = _mm_set1_ps(r.sv), eps = _mm_set1_ps(1e-4f), zero = _mm_setzero_ps();
  const __m128i idv = _mm_set1_epi32(id);
  for (int i = 0; i < n; i += 4) {
    const __m128 x = _mm_loadu_ps(bx + i), y = _mm_loadu_ps(by + i), z = _mm_loadu_ps(bz + i);
    const __m128 nb = _mm_add_ps(_mm_add_ps(_mm_mul_ps(nx, x), _mm_mul_ps(ny, y)), _mm_mul_ps(nz, z));
    const __m128 t = _mm_div_ps(k, nb);
    const __m128 u = _mm_add_ps(_mm_mul_ps(t, _mm_add_ps(_mm_add_ps(_mm_mul_ps(ux, x), _mm_mul_ps(uy, y)), _mm_mul_ps(uz, z))), u0);
    const __m128 v = _mm_add_ps(_mm_mul_ps(t, _mm_add_ps(_mm_add_ps(_mm_mul_ps(vx, x), _mm_mul_ps(vy, y)), _mm_mul_ps(vz, z))), v0);
    const __m128 ot = _mm_loadu_ps(bt + i);
    // Ordered comparisons: NaN or ±inf (ray parallel to the plane) never hit.
    __m128 m = _mm_and_ps(_mm_cmpgt_ps(t, eps), _mm_cmplt_ps(t, ot));
    m = _mm_and_ps(m, _mm_and_ps(_mm_cmpge_ps(u, zero), _mm_cmple_ps(u, su)));
    m = _mm_and_ps(m, _mm_and_ps(_mm_cmpge_ps(v, zero), _mm_cmple_ps(v, sv)));
    if (_mm_movemask_ps(m) == 0) continue;
    auto blend = [&m](__m128 a, __m128 b) { return _mm_or_ps(_mm_and_ps(m, a), _mm_andnot_ps(m, b)); };
    _mm_storeu_ps(bt + i, blend(t, ot));
    _mm_storeu_ps(bu + i, blend(u, _mm_loadu_ps(bu + i)));
    _mm_storeu_ps(bv + i, blend(v, _mm_loadu_ps(bv + i)));
    _mm_storeu_ps(bnb + i, blend(nb, _mm_loadu_ps(bnb + i)));
    const __m128i mi = _mm_castps_si128(m);
    const __m128i old = _mm_loadu_si128(reinterpret_cast<const __m128i*>(bid + i));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(bid + i), _mm_or_si128(_mm_and_si128(mi, idv), _mm_andnot_si128(mi, old)));
  }
#else
  for (int i = 0; i < n; ++i) {
    const float nb = r.nx * bx[i] + r.ny * by[i] + r.nz * bz[i];
    const float t = r.k / nb;
    const float u = t * (r.ux * bx[i] + r.uy * by[i] + r.uz * bz[i]) + r.u0;
    const float v = t * (r.vx * bx[i] + r.vy * by[i] + r.vz * bz[i]) + r.v0;
    if (t > 1e-4f && t < bt[i] && u >= 0.0f && u <= r.su && v >= 0.0f && v <= r.sv) {
      bt[i] = t;
      bu[i] = u;
      bv[i] = v;
      bnb[i] = nb;
      bid[i] = id;
    }
  }
#endif
}

}  // namespace

void CameraRenderer::pass(const Scene& scene, const Pose& T_wc, bool with_depth) {
  // Rectangles in the camera frame: plane n_c · x_c = k, surface coordinates
  // u = t (e_u,c · b) + u0 with u0 = e_u · (p_wc − origin) for the ray x_c = t b.
  const Eigen::Matrix3d R_cw = T_wc.R().transpose();
  rects_.clear();
  for (const Rect& r : scene.rects) {
    const Eigen::Vector3d n = r.normal();
    const Eigen::Vector3d n_c = R_cw * n;
    const Eigen::Vector3d u_c = R_cw * r.e_u;
    const Eigen::Vector3d v_c = R_cw * r.e_v;
    const Eigen::Vector3d rel = T_wc.p - r.origin;
    const Eigen::Vector3d centre_w = r.origin + 0.5 * r.size_u * r.e_u + 0.5 * r.size_v * r.e_v;
    RectC c;
    c.nx = static_cast<float>(n_c.x());
    c.ny = static_cast<float>(n_c.y());
    c.nz = static_cast<float>(n_c.z());
    c.k = static_cast<float>(-n.dot(rel));
    c.ux = static_cast<float>(u_c.x());
    c.uy = static_cast<float>(u_c.y());
    c.uz = static_cast<float>(u_c.z());
    c.u0 = static_cast<float>(r.e_u.dot(rel));
    c.vx = static_cast<float>(v_c.x());
    c.vy = static_cast<float>(v_c.y());
    c.vz = static_cast<float>(v_c.z());
    c.v0 = static_cast<float>(r.e_v.dot(rel));
    c.su = static_cast<float>(r.size_u);
    c.sv = static_cast<float>(r.size_v);
    c.tu = static_cast<float>(r.tex_offset_u);
    c.tv = static_cast<float>(r.tex_offset_v);
    c.brightness = static_cast<float>(r.brightness);
    c.tex = &scene.textures[static_cast<size_t>(r.texture)];
    c.centre = (R_cw * (centre_w - T_wc.p)).cast<float>();
    c.radius = static_cast<float>(0.5 * std::hypot(r.size_u, r.size_v));
    const double d = c.centre.cast<double>().norm();
    c.inv_dist = static_cast<float>(1.0 / std::max(d, 1e-9));
    c.sin_beta = static_cast<float>(std::min(1.0, c.radius / std::max(d, 1e-9)));
    c.cos_beta = std::sqrt(1.0f - c.sin_beta * c.sin_beta);
    c.beta = std::asin(c.sin_beta);
    rects_.push_back(c);
  }
  const int ss2 = ss_ * ss_;
  const float inv_ss2 = 1.0f / static_cast<float>(ss2);
  const float bg = static_cast<float>(opts_.background);
  const int n = tile_samples_;
  for (size_t ti = 0; ti < tiles_.size(); ++ti) {
    const Tile& tile = tiles_[ti];
    if (tile.half_angle < 0) continue;  // no valid ray in this tile
    // Cull: the rectangle's bounding sphere must overlap the tile's cone, and some ray of the cone
    // must reach the plane's front (t > 0 needs sign(n·b) = sign(k)).
    tile_rects_.clear();
    const float cos_t = std::cos(tile.half_angle), sin_t = std::sin(tile.half_angle);
    for (int k = 0; k < static_cast<int>(rects_.size()); ++k) {
      const RectC& r = rects_[static_cast<size_t>(k)];
      // Sphere: the angle between axis and centre must not exceed θ + β, β = asin(radius / d);
      // compared through cosines: cos(angle) >= cos θ cos β − sin θ sin β (when θ + β < π).
      if (r.sin_beta < 1.0f && tile.half_angle + r.beta < 3.14159f) {
        const float c = tile.axis.dot(r.centre) * r.inv_dist;
        if (c < cos_t * r.cos_beta - sin_t * r.sin_beta) continue;
      }
      // Plane side: with α = angle(axis, n), k > 0 needs α − θ < π/2 (n·axis > −sin θ),
      // k < 0 needs α + θ > π/2 (n·axis < sin θ).
      const float na = tile.axis.x() * r.nx + tile.axis.y() * r.ny + tile.axis.z() * r.nz;
      if (r.k > 0 && na <= -sin_t) continue;
      if (r.k < 0 && na >= sin_t) continue;
      tile_rects_.push_back(k);
    }
    const size_t base = ti * static_cast<size_t>(n);
    const float* bx = bx_.data() + base;
    const float* by = by_.data() + base;
    const float* bz = bz_.data() + base;
    float* bt = best_t_.data();
    float* bu = best_u_.data();
    float* bv = best_v_.data();
    float* bnb = best_nb_.data();
    int* bid = best_id_.data();
    for (int i = 0; i < n; ++i) {
      bt[i] = FLT_MAX;
      bid[i] = -1;
    }
    for (int k : tile_rects_) intersectTile(rects_[static_cast<size_t>(k)], k, n, bx, by, bz, bt, bu, bv, bnb, bid);
    // Shading: one texture lookup per ray, accumulated into the pixel.
    for (int i = 0; i < n; i += ss2) {
      const int p = sample_pixel_[base + static_cast<size_t>(i)];
      if (p < 0) continue;
      float sum = 0.0f;
      for (int s = 0; s < ss2; ++s) {
        const int j = i + s;
        if (bid[j] < 0) {
          sum += bg;
          continue;
        }
        const RectC& r = rects_[static_cast<size_t>(bid[j])];
        const float footprint = bt[j] * pix_angle_[base + static_cast<size_t>(j)] / std::max(std::fabs(bnb[j]), 0.05f);
        sum += r.brightness * r.tex->sample(bu[j] + r.tu, bv[j] + r.tv, footprint);
      }
      accum_[static_cast<size_t>(p)] += sum * inv_ss2;
      if (with_depth) depth_[static_cast<size_t>(p)] = bid[i] >= 0 ? bt[i] * bz[i] : 0.0f;
    }
  }
}

void CameraRenderer::render(const Scene& scene, const std::vector<Pose>& T_wc, double gain,
                            uint64_t noise_seed, cv::Mat* image, cv::Mat* depth_m) {
  std::fill(accum_.begin(), accum_.end(), 0.0f);
  const int n = static_cast<int>(T_wc.size());
  const int mid = n / 2;
  for (int i = 0; i < n; ++i) pass(scene, T_wc[static_cast<size_t>(i)], depth_m != nullptr && i == mid);
  image->create(h_, w_, CV_8UC1);
  const float scale = static_cast<float>(gain * opts_.white_dn) / static_cast<float>(std::max(n, 1));
  const float black = static_cast<float>(opts_.black_level);
  const float sigma = static_cast<float>(opts_.noise_sigma);
  FastRng rng{noise_seed * 0x9E3779B97F4A7C15ULL + 0x2545F4914F6CDD1DULL};
  for (int y = 0; y < h_; ++y) {
    uint8_t* row = image->ptr<uint8_t>(y);
    for (int x = 0; x < w_; ++x) {
      const size_t p = static_cast<size_t>(y) * w_ + x;
      float val = black + scale * accum_[p] * vignette_[p];
      if (sigma > 0) val += sigma * rng.normal();
      // Round half up after clamping (val >= 0), cheaper than std::lround.
      row[x] = mask_[p] ? static_cast<uint8_t>(std::clamp(val, 0.0f, 255.0f) + 0.5f) : 0;
    }
  }
  if (depth_m) {
    depth_m->create(h_, w_, CV_32FC1);
    for (int y = 0; y < h_; ++y) {
      float* row = depth_m->ptr<float>(y);
      for (int x = 0; x < w_; ++x) {
        const size_t p = static_cast<size_t>(y) * w_ + x;
        row[x] = mask_[p] ? depth_[p] : 0.0f;
      }
    }
  }
}

}  // namespace msvio::sim
