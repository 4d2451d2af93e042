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

/// xorshift64* — a tiny, fully specified generator; seeds the per-lane noise generators.
struct FastRng {
  uint64_t s;
  uint64_t next() {
    s ^= s >> 12;
    s ^= s << 25;
    s ^= s >> 27;
    return s * 2685821657736338717ULL;
  }
};

/// Four interleaved xorshift128 generators (Marsaglia 2003), one per SIMD lane: image noise for
/// 4 pixels per step. The SSE2 and the scalar code below produce the same numbers.
struct NoiseLanes {
  alignas(16) uint32_t x[4], y[4], z[4], w[4];
  explicit NoiseLanes(uint64_t seed) {
    FastRng r{seed};
    for (int k = 0; k < 4; ++k) {
      const uint64_t a = r.next(), b = r.next();
      x[k] = static_cast<uint32_t>(a);
      y[k] = static_cast<uint32_t>(a >> 32);
      z[k] = static_cast<uint32_t>(b);
      w[k] = static_cast<uint32_t>(b >> 32) | 1u;  // never the all-zero state
    }
  }
  /// Scalar form: the next 4 approximately N(0, 1) values (Irwin-Hall sum of four 16-bit
  /// uniforms per lane, rescaled to unit variance; tails bounded at ±3.46σ).
  void normal4(float* out) {
    uint32_t s4[4] = {0, 0, 0, 0};
    for (int step = 0; step < 2; ++step) {
      for (int k = 0; k < 4; ++k) {
        const uint32_t t = x[k] ^ (x[k] << 11);
        x[k] = y[k];
        y[k] = z[k];
        z[k] = w[k];
        w[k] = (w[k] ^ (w[k] >> 19)) ^ (t ^ (t >> 8));
        s4[k] += (w[k] & 0xFFFFu) + (w[k] >> 16);
      }
    }
    for (int k = 0; k < 4; ++k) out[k] = (static_cast<float>(static_cast<int32_t>(s4[k])) * (1.0f / 65536.0f) - 2.0f) * 1.7320508f;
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
  r.shade_.resize(r.tile_samples_);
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
      Tile T{tx * kTile, ty * kTile, Eigen::Vector3f::Zero(), -1.0f, 1.0f, 0.0f, {}};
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
        // Bounding pyramid: tangent-plane coordinates of every ray in a frame (e1, e2, axis).
        if (max_angle < 1.2) {  // < 69°: tangents stay well-conditioned
          const Eigen::Vector3d e1 = axis.unitOrthogonal(), e2 = axis.cross(e1);
          double lo1 = 1e9, hi1 = -1e9, lo2 = 1e9, hi2 = -1e9;
          for (int i = 0; i < r.tile_samples_; ++i) {
            const size_t k = tile * r.tile_samples_ + i;
            const Eigen::Vector3d b(r.bx_[k], r.by_[k], r.bz_[k]);
            if (b.squaredNorm() == 0) continue;
            const double a = b.dot(axis);
            lo1 = std::min(lo1, b.dot(e1) / a);
            hi1 = std::max(hi1, b.dot(e1) / a);
            lo2 = std::min(lo2, b.dot(e2) / a);
            hi2 = std::max(hi2, b.dot(e2) / a);
          }
          constexpr double kMargin = 1e-3;  // float rounding of the per-frame corner tests
          const Eigen::Vector3d planes[4] = {e1 - (hi1 + kMargin) * axis, -e1 + (lo1 - kMargin) * axis,
                                             e2 - (hi2 + kMargin) * axis, -e2 + (lo2 - kMargin) * axis};
          for (int q = 0; q < 4; ++q) {
            for (int c = 0; c < 3; ++c) T.plane[q][c] = static_cast<float>(planes[q][c]);
          }
        }
      }
      T.cos_t = std::cos(T.half_angle);
      T.sin_t = std::sin(T.half_angle);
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

#if defined(__SSE2__)
/// floor(x) for |x| < 2^31, also returned as integers in `xi`.
inline __m128 floorPs(__m128 x, __m128i* xi) {
  const __m128i t = _mm_cvttps_epi32(x);
  // Truncation rounds negative non-integers up: subtract 1 there (the compare mask is −1).
  const __m128i i = _mm_add_epi32(t, _mm_castps_si128(_mm_cmpgt_ps(_mm_cvtepi32_ps(t), x)));
  *xi = i;
  return _mm_cvtepi32_ps(i);
}

/// log2(x) for x >= 1 from the float's exponent plus a linear mantissa (|error| < 0.09 levels),
/// the same approximation as Texture::sample.
inline __m128 log2Approx(__m128 x) {
  const __m128i bits = _mm_castps_si128(x);
  const __m128 e = _mm_cvtepi32_ps(_mm_sub_epi32(_mm_srli_epi32(bits, 23), _mm_set1_epi32(127)));
  const __m128 m = _mm_castsi128_ps(
      _mm_or_si128(_mm_and_si128(bits, _mm_set1_epi32(0x007FFFFF)), _mm_set1_epi32(0x3F800000)));
  return _mm_add_ps(e, _mm_sub_ps(m, _mm_set1_ps(1.0f)));
}

/// Bilinear lookups of 4 rays at surface coordinates (u, v) [m] in mip level `l` (wrap-around),
/// in 16-bit units. SSE2 has no gather: per ray the 2x2 quad is two unaligned 32-bit loads
/// (the padded layout of Texture::levelData keeps a quad's texels pairwise adjacent).
inline __m128 bilinear4(const Texture& tex, int l, __m128 u, __m128 v) {
  const __m128 s = _mm_set1_ps(tex.levelScale(l)), half = _mm_set1_ps(0.5f);
  const __m128 x = _mm_sub_ps(_mm_mul_ps(u, s), half), y = _mm_sub_ps(_mm_mul_ps(v, s), half);
  __m128i xi, yi;
  const __m128 fx = _mm_sub_ps(x, floorPs(x, &xi));
  const __m128 fy = _mm_sub_ps(y, floorPs(y, &yi));
  const int lg = tex.log2Size() - l;
  const int stride = (1 << lg) + 1;
  const __m128i mask = _mm_set1_epi32((1 << lg) - 1);
  const __m128i ym = _mm_and_si128(yi, mask);
  // Row offset (y mod n) · (n + 1) without a 32-bit multiply (SSE2): (y << lg) + y.
  const __m128i idx = _mm_add_epi32(_mm_add_epi32(_mm_sll_epi32(ym, _mm_cvtsi32_si128(lg)), ym), _mm_and_si128(xi, mask));
  alignas(16) int32_t id[4];
  _mm_store_si128(reinterpret_cast<__m128i*>(id), idx);
  const uint16_t* d = tex.levelData(l);
  auto pair = [](const uint16_t* p) {
    int32_t w;
    std::memcpy(&w, p, sizeof w);
    return w;
  };
  const __m128i r0 = _mm_setr_epi32(pair(d + id[0]), pair(d + id[1]), pair(d + id[2]), pair(d + id[3]));
  const uint16_t* d1 = d + stride;
  const __m128i r1 = _mm_setr_epi32(pair(d1 + id[0]), pair(d1 + id[1]), pair(d1 + id[2]), pair(d1 + id[3]));
  const __m128i lo = _mm_set1_epi32(0xFFFF);
  const __m128 a00 = _mm_cvtepi32_ps(_mm_and_si128(r0, lo)), a01 = _mm_cvtepi32_ps(_mm_srli_epi32(r0, 16));
  const __m128 a10 = _mm_cvtepi32_ps(_mm_and_si128(r1, lo)), a11 = _mm_cvtepi32_ps(_mm_srli_epi32(r1, 16));
  const __m128 a = _mm_add_ps(a00, _mm_mul_ps(fx, _mm_sub_ps(a01, a00)));
  const __m128 b = _mm_add_ps(a10, _mm_mul_ps(fx, _mm_sub_ps(a11, a10)));
  return _mm_add_ps(a, _mm_mul_ps(fy, _mm_sub_ps(b, a)));
}

/// Trilinear shading of 4 rays that hit the same rectangle `r`: albedo × brightness.
/// The two mip levels l0, l0 + 1 are shared by the 4 rays (l0 from the smallest footprint), the
/// blend weight lod − l0 is per ray and clamped to [0, 1].
inline __m128 shade4(const CameraRenderer::RectC& r, const float* t, const float* nb, const float* pa,
                     const float* u, const float* v) {
  const Texture& tex = *r.tex;
  const __m128 abs_nb = _mm_andnot_ps(_mm_set1_ps(-0.0f), _mm_loadu_ps(nb));
  // Footprint on the surface in level-0 texels: range × pixel angle / |cos incidence|.
  const __m128 texels = _mm_div_ps(_mm_mul_ps(_mm_mul_ps(_mm_loadu_ps(t), _mm_loadu_ps(pa)), _mm_set1_ps(tex.invTexel())),
                                   _mm_max_ps(abs_nb, _mm_set1_ps(0.05f)));
  const __m128 lod = log2Approx(_mm_max_ps(texels, _mm_set1_ps(1.0f)));
  __m128 m = _mm_min_ps(lod, _mm_shuffle_ps(lod, lod, _MM_SHUFFLE(1, 0, 3, 2)));
  m = _mm_min_ps(m, _mm_shuffle_ps(m, m, _MM_SHUFFLE(2, 3, 0, 1)));
  const int l0 = std::min(_mm_cvttss_si32(m), tex.levels() - 2);
  const __m128 f = _mm_min_ps(_mm_max_ps(_mm_sub_ps(lod, _mm_set1_ps(static_cast<float>(l0))), _mm_setzero_ps()),
                              _mm_set1_ps(1.0f));
  const __m128 uu = _mm_add_ps(_mm_loadu_ps(u), _mm_set1_ps(r.tu));
  const __m128 vv = _mm_add_ps(_mm_loadu_ps(v), _mm_set1_ps(r.tv));
  const __m128 scale = _mm_set1_ps(r.brightness * (1.0f / 65535.0f));
  const int fine = _mm_movemask_ps(_mm_cmplt_ps(f, _mm_set1_ps(1.0f)));
  const int coarse = _mm_movemask_ps(_mm_cmpgt_ps(f, _mm_setzero_ps()));
  // Skip a level that no ray needs (close surfaces: all rays at level 0 with weight 0).
  if (coarse == 0) return _mm_mul_ps(bilinear4(tex, l0, uu, vv), scale);
  if (fine == 0) return _mm_mul_ps(bilinear4(tex, l0 + 1, uu, vv), scale);
  const __m128 a = bilinear4(tex, l0, uu, vv);
  const __m128 b = bilinear4(tex, l0 + 1, uu, vv);
  return _mm_mul_ps(_mm_add_ps(a, _mm_mul_ps(f, _mm_sub_ps(b, a))), scale);
}
#endif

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
    for (int q = 0; q < 4; ++q) {
      const Eigen::Vector3d corner_w = r.origin + ((q & 1) ? r.size_u : 0.0) * r.e_u + ((q & 2) ? r.size_v : 0.0) * r.e_v;
      const Eigen::Vector3d corner_c = R_cw * (corner_w - T_wc.p);
      for (int k = 0; k < 3; ++k) c.corner[q][k] = static_cast<float>(corner_c[k]);
    }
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
    const float cos_t = tile.cos_t, sin_t = tile.sin_t;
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
      // Pyramid: a convex rectangle with all four corners outside one side plane misses the tile.
      bool outside = false;
      for (int q = 0; q < 4 && !outside; ++q) {
        const float* pl = tile.plane[q];
        outside = true;
        for (int c = 0; c < 4 && outside; ++c) {
          outside = pl[0] * r.corner[c][0] + pl[1] * r.corner[c][1] + pl[2] * r.corner[c][2] > 0.0f;
        }
      }
      if (outside) continue;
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
    // Shading: a texture lookup per ray, 4 rays at a time where they hit the same rectangle.
    const float* pa = pix_angle_.data() + base;
    float* sh = shade_.data();
    for (int i = 0; i < n; i += 4) {
      const int id = bid[i];
#if defined(__SSE2__)
      if (id >= 0 && bid[i + 1] == id && bid[i + 2] == id && bid[i + 3] == id) {
        _mm_storeu_ps(sh + i, shade4(rects_[static_cast<size_t>(id)], bt + i, bnb + i, pa + i, bu + i, bv + i));
        continue;
      }
#endif
      for (int j = i; j < i + 4; ++j) {
        if (bid[j] < 0) {
          sh[j] = bg;
          continue;
        }
        const RectC& r = rects_[static_cast<size_t>(bid[j])];
        const float footprint = bt[j] * pa[j] / std::max(std::fabs(bnb[j]), 0.05f);
        sh[j] = r.brightness * r.tex->sample(bu[j] + r.tu, bv[j] + r.tv, footprint);
      }
    }
    const int* sp = sample_pixel_.data() + base;
    if (ss2 == 1) {
      for (int i = 0; i < n; i += 4) {
#if defined(__SSE2__)
        if (sp[i] >= 0 && sp[i + 3] == sp[i] + 3) {  // 4 consecutive pixels of one image row
          float* a = accum_.data() + sp[i];
          _mm_storeu_ps(a, _mm_add_ps(_mm_loadu_ps(a), _mm_loadu_ps(sh + i)));
          continue;
        }
#endif
        for (int j = i; j < i + 4; ++j) {
          if (sp[j] >= 0) accum_[static_cast<size_t>(sp[j])] += sh[j];
        }
      }
    } else {
      for (int i = 0; i < n; i += ss2) {
        if (sp[i] < 0) continue;
        float sum = 0.0f;
        for (int s = 0; s < ss2; ++s) sum += sh[i + s];
        accum_[static_cast<size_t>(sp[i])] += sum * inv_ss2;
      }
    }
    if (with_depth) {
      for (int i = 0; i < n; i += ss2) {
        if (sp[i] >= 0) depth_[static_cast<size_t>(sp[i])] = bid[i] >= 0 ? bt[i] * bz[i] : 0.0f;
      }
    }
  }
}

void CameraRenderer::render(const Scene& scene, const std::vector<Pose>& T_wc, double gain,
                            uint64_t noise_seed, cv::Mat* image, cv::Mat* depth_m) {
  std::fill(accum_.begin(), accum_.end(), 0.0f);
  const int n = static_cast<int>(T_wc.size());
  const int mid = n / 2;
  for (int i = 0; i < n; ++i) pass(scene, T_wc[static_cast<size_t>(i)], depth_m != nullptr && i == mid);
  if (!image->isContinuous()) image->release();  // the loop below writes a flat array
  image->create(h_, w_, CV_8UC1);
  const float scale = static_cast<float>(gain * opts_.white_dn) / static_cast<float>(std::max(n, 1));
  const float black = static_cast<float>(opts_.black_level);
  const float sigma = static_cast<float>(opts_.noise_sigma);
  NoiseLanes rng(noise_seed * 0x9E3779B97F4A7C15ULL + 0x2545F4914F6CDD1DULL);
  // Image formation per pixel (flat index; the Mat is continuous): black + scale · albedo ·
  // vignette + σ · noise, clamped to [0, 255], rounded half up, 0 where masked.
  uint8_t* out = image->data;
  const int np = w_ * h_;
  int p = 0;
#if defined(__SSE2__)
  __m128i nx = _mm_load_si128(reinterpret_cast<const __m128i*>(rng.x));
  __m128i ny = _mm_load_si128(reinterpret_cast<const __m128i*>(rng.y));
  __m128i nz = _mm_load_si128(reinterpret_cast<const __m128i*>(rng.z));
  __m128i nw = _mm_load_si128(reinterpret_cast<const __m128i*>(rng.w));
  const __m128i lo16 = _mm_set1_epi32(0xFFFF);
  auto step = [&]() {
    const __m128i t = _mm_xor_si128(nx, _mm_slli_epi32(nx, 11));
    nx = ny;
    ny = nz;
    nz = nw;
    nw = _mm_xor_si128(_mm_xor_si128(nw, _mm_srli_epi32(nw, 19)), _mm_xor_si128(t, _mm_srli_epi32(t, 8)));
    return _mm_add_epi32(_mm_and_si128(nw, lo16), _mm_srli_epi32(nw, 16));
  };
  const __m128 vblack = _mm_set1_ps(black), vscale = _mm_set1_ps(scale), vsigma = _mm_set1_ps(sigma);
  const __m128 inv16 = _mm_set1_ps(1.0f / 65536.0f), two = _mm_set1_ps(2.0f), sqrt3 = _mm_set1_ps(1.7320508f);
  const __m128 zero = _mm_setzero_ps(), top = _mm_set1_ps(255.0f), half = _mm_set1_ps(0.5f);
  auto pixels4 = [&](int q) {
    __m128 val = _mm_add_ps(vblack, _mm_mul_ps(_mm_mul_ps(vscale, _mm_loadu_ps(&accum_[static_cast<size_t>(q)])),
                                               _mm_loadu_ps(&vignette_[static_cast<size_t>(q)])));
    if (sigma > 0) {
      const __m128i s4 = _mm_add_epi32(step(), step());
      const __m128 nrm = _mm_mul_ps(_mm_sub_ps(_mm_mul_ps(_mm_cvtepi32_ps(s4), inv16), two), sqrt3);
      val = _mm_add_ps(val, _mm_mul_ps(vsigma, nrm));
    }
    return _mm_cvttps_epi32(_mm_add_ps(_mm_min_ps(_mm_max_ps(val, zero), top), half));
  };
  for (; p + 16 <= np; p += 16) {
    const __m128i a = pixels4(p), b = pixels4(p + 4), c = pixels4(p + 8), d = pixels4(p + 12);
    const __m128i v8 = _mm_packus_epi16(_mm_packs_epi32(a, b), _mm_packs_epi32(c, d));
    const __m128i m = _mm_cmpgt_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(&mask_[static_cast<size_t>(p)])),
                                     _mm_setzero_si128());
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + p), _mm_and_si128(v8, m));
  }
  _mm_store_si128(reinterpret_cast<__m128i*>(rng.x), nx);
  _mm_store_si128(reinterpret_cast<__m128i*>(rng.y), ny);
  _mm_store_si128(reinterpret_cast<__m128i*>(rng.z), nz);
  _mm_store_si128(reinterpret_cast<__m128i*>(rng.w), nw);
#endif
  // Scalar tail (and non-SSE2 builds): the same arithmetic and the same noise sequence.
  for (; p < np; p += 4) {
    float nrm[4] = {0, 0, 0, 0};
    if (sigma > 0) rng.normal4(nrm);
    for (int k = 0; k < 4 && p + k < np; ++k) {
      const size_t q = static_cast<size_t>(p + k);
      float val = black + scale * accum_[q] * vignette_[q];
      if (sigma > 0) val += sigma * nrm[k];
      out[q] = mask_[q] ? static_cast<uint8_t>(std::min(std::max(val, 0.0f), 255.0f) + 0.5f) : 0;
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
