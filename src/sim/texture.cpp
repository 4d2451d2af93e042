#include "msvio/sim/texture.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "msvio/sim/random.h"

namespace msvio::sim {
namespace {

inline int floorInt(float x) {
  const int i = static_cast<int>(x);
  return i - (x < static_cast<float>(i));
}

bool isPowerOfTwo(int n) { return n > 0 && (n & (n - 1)) == 0; }

/// Periodic multi-scale value noise (fBm), zero mean and unit standard deviation.
/// Octaves from 4x the feature size down to 2 texels, amplitude x0.6 per halving.
std::vector<float> valueNoise(int n, double feature_texels, Rng& rng) {
  std::vector<float> out(static_cast<size_t>(n) * n, 0.0f);
  double cell = std::min<double>(n, 4.0 * feature_texels);
  double amp = 1.0;
  std::vector<float> lattice;
  while (cell >= 2.0) {
    const int period = std::max(1, static_cast<int>(std::lround(n / cell)));
    const double c = static_cast<double>(n) / period;  // exact divisor of n: tiles seamlessly
    lattice.resize(static_cast<size_t>(period) * period);
    for (float& x : lattice) x = static_cast<float>(rng.uniform() * 2.0 - 1.0);
    for (int y = 0; y < n; ++y) {
      const double gy = (y + 0.5) / c;
      const int iy = static_cast<int>(std::floor(gy));
      double fy = gy - iy;
      fy = fy * fy * fy * (fy * (fy * 6 - 15) + 10);  // quintic fade: C2 noise
      const int y0 = iy % period, y1 = (iy + 1) % period;
      for (int x = 0; x < n; ++x) {
        const double gx = (x + 0.5) / c;
        const int ix = static_cast<int>(std::floor(gx));
        double fx = gx - ix;
        fx = fx * fx * fx * (fx * (fx * 6 - 15) + 10);
        const int x0 = ix % period, x1 = (ix + 1) % period;
        const double a = lattice[y0 * period + x0] * (1 - fx) + lattice[y0 * period + x1] * fx;
        const double b = lattice[y1 * period + x0] * (1 - fx) + lattice[y1 * period + x1] * fx;
        out[static_cast<size_t>(y) * n + x] += static_cast<float>(amp * (a * (1 - fy) + b * fy));
      }
    }
    cell *= 0.5;
    amp *= 0.6;
  }
  double mean = 0, sq = 0;
  for (float v : out) mean += v;
  mean /= out.size();
  for (float v : out) sq += (v - mean) * (v - mean);
  const double sd = std::sqrt(sq / out.size()) + 1e-12;
  for (float& v : out) v = static_cast<float>((v - mean) / sd);
  return out;
}

/// Draws `shape` at its position and at the wrapped copies so that the texture tiles.
template <typename Draw>
void drawWrapped(int n, Draw draw) {
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) draw(cv::Point2d(dx * n, dy * n));
  }
}

/// Random discs (blobs) or rotated rectangles (edges) over a background, 8-bit canvas with
/// anti-aliased edges (4 sub-pixel bits), values in [0, 1] after conversion.
std::vector<float> shapes(int n, double feature_texels, bool rects, Rng& rng) {
  cv::Mat canvas(n, n, CV_8UC1, cv::Scalar(128));
  const double area = static_cast<double>(n) * n;
  const int count = static_cast<int>(std::clamp(1.2 * area / (feature_texels * feature_texels), 4.0, 20000.0));
  constexpr int kShift = 4;
  constexpr double kScale = 1 << kShift;
  for (int i = 0; i < count; ++i) {
    const cv::Point2d c(rng.uniform(0, n), rng.uniform(0, n));
    const double size = feature_texels * std::exp(rng.uniform(std::log(0.25), std::log(1.5)));
    const int grey = static_cast<int>(rng.uniform(0, 255.99));
    if (!rects) {
      drawWrapped(n, [&](const cv::Point2d& o) {
        cv::circle(canvas, cv::Point(cvRound((c.x + o.x) * kScale), cvRound((c.y + o.y) * kScale)),
                   cvRound(0.5 * size * kScale), cv::Scalar(grey), cv::FILLED, cv::LINE_AA, kShift);
      });
    } else {
      const double ang = rng.uniform(0, M_PI);
      const double aspect = rng.uniform(0.3, 1.0);
      const double hx = 0.5 * size, hy = 0.5 * size * aspect;
      drawWrapped(n, [&](const cv::Point2d& o) {
        cv::Point pts[4];
        const double ca = std::cos(ang), sa = std::sin(ang);
        const double sx[4] = {-hx, hx, hx, -hx}, sy[4] = {-hy, -hy, hy, hy};
        for (int k = 0; k < 4; ++k) {
          pts[k] = cv::Point(cvRound((c.x + o.x + ca * sx[k] - sa * sy[k]) * kScale),
                             cvRound((c.y + o.y + sa * sx[k] + ca * sy[k]) * kScale));
        }
        cv::fillConvexPoly(canvas, pts, 4, cv::Scalar(grey), cv::LINE_AA, kShift);
      });
    }
  }
  std::vector<float> out(static_cast<size_t>(n) * n);
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) out[static_cast<size_t>(y) * n + x] = canvas.at<uint8_t>(y, x) / 255.0f;
  }
  return out;
}

/// Applies mean/contrast to a zero-mean signal `z` with deviation scale `sd`, clamps to [0, 1].
void toAlbedo(std::vector<float>& z, double mean, double contrast, double sd) {
  for (float& v : z) v = static_cast<float>(std::clamp(mean + contrast * sd * v, 0.0, 1.0));
}

}  // namespace

Status TextureSpec::validate() const {
  if (type != "image" && !isPowerOfTwo(size)) {
    return Status::Errorf("texture size {} is not a power of two", size);
  }
  if (type == "image" && file.empty()) return Status::Error("texture type 'image' needs 'file'");
  if (type == "markers" && markers.size() % 2 != 0) {
    return Status::Error("texture 'markers' must list u, v pairs");
  }
  return Status::Ok();
}

Texture Texture::fromImage(std::vector<float> level0, int size, double texel_m) {
  Texture t;
  t.size_ = size;
  t.texel_m_ = texel_m;
  t.inv_texel_ = static_cast<float>(1.0 / texel_m);
  t.log2_size_ = 0;
  while ((1 << t.log2_size_) < size) ++t.log2_size_;
  t.levels_.push_back(std::move(level0));
  for (int l = 0; l < kMaxLevels; ++l) t.level_scale_[l] = t.inv_texel_ / static_cast<float>(1 << l);
  for (int n = size / 2; n >= 1; n /= 2) {
    const std::vector<float>& prev = t.levels_.back();
    std::vector<float> next(static_cast<size_t>(n) * n);
    const int m = 2 * n;
    for (int y = 0; y < n; ++y) {
      for (int x = 0; x < n; ++x) {
        const size_t a = static_cast<size_t>(2 * y) * m + 2 * x;
        next[static_cast<size_t>(y) * n + x] = 0.25f * (prev[a] + prev[a + 1] + prev[a + m] + prev[a + m + 1]);
      }
    }
    t.levels_.push_back(std::move(next));
  }
  // 16-bit texels for lookups: half the cache footprint of float, 1.5e-5 resolution. Rows and
  // columns are padded by one wrapped texel so that a bilinear 2x2 quad never wraps: it is two
  // 32-bit loads (renderer.cpp).
  for (size_t l = 0; l < t.levels_.size(); ++l) {
    const std::vector<float>& lvl = t.levels_[l];
    const int m = size >> l, stride = m + 1;
    std::vector<uint16_t> q(static_cast<size_t>(stride) * stride);
    for (int y = 0; y <= m; ++y) {
      for (int x = 0; x <= m; ++x) {
        const float v = lvl[static_cast<size_t>(y % m) * m + x % m];
        q[static_cast<size_t>(y) * stride + x] = static_cast<uint16_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 65535.0f));
      }
    }
    t.q_levels_.push_back(std::move(q));
  }
  t.levels_.clear();
  t.levels_.shrink_to_fit();
  return t;
}

Result<Texture> Texture::create(const TextureSpec& spec, uint64_t seed) {
  const Status st = spec.validate();
  if (!st.ok()) return st;
  Rng rng(mixSeed(seed + 0x51ED270B27ULL * static_cast<uint64_t>(spec.seed_offset + 1)));
  const int n = spec.size;
  const double feat = std::max(1.0, spec.feature_scale_m / spec.texel_m);
  std::vector<float> img;
  const std::string& ty = spec.type;
  if (ty == "noise" || ty == "low_texture") {
    img = valueNoise(n, feat, rng);
    toAlbedo(img, spec.mean, spec.contrast, ty == "noise" ? 0.18 : 0.01);
  } else if (ty == "blobs" || ty == "edges") {
    img = shapes(n, feat, ty == "edges", rng);
    for (float& v : img) v = static_cast<float>(std::clamp(spec.mean + spec.contrast * (v - 0.5), 0.0, 1.0));
  } else if (ty == "mixed") {
    // Realistic clutter: coarse noise shading + blobs + sharp-edged shapes + fine grain.
    std::vector<float> noise = valueNoise(n, 3.0 * feat, rng);
    std::vector<float> blobs = shapes(n, feat, false, rng);
    std::vector<float> rects = shapes(n, 1.5 * feat, true, rng);
    std::vector<float> grain = valueNoise(n, 2.0, rng);
    img.resize(noise.size());
    for (size_t i = 0; i < img.size(); ++i) {
      const double z = 0.10 * noise[i] + 0.5 * (blobs[i] - 0.5) + 0.4 * (rects[i] - 0.5) + 0.03 * grain[i];
      img[i] = static_cast<float>(z);
    }
    toAlbedo(img, spec.mean, spec.contrast, 1.0);
  } else if (ty == "markers") {
    // Bright discs on a flat background; coverage by 8x8 supersampling inside each disc's box.
    img.assign(static_cast<size_t>(n) * n, static_cast<float>(spec.mean));
    const double r = spec.marker_radius_m / spec.texel_m;
    for (size_t m = 0; m + 1 < spec.markers.size(); m += 2) {
      const double cx = spec.markers[m] / spec.texel_m, cy = spec.markers[m + 1] / spec.texel_m;
      for (int y = std::max(0, static_cast<int>(cy - r) - 1); y <= std::min(n - 1, static_cast<int>(cy + r) + 1); ++y) {
        for (int x = std::max(0, static_cast<int>(cx - r) - 1); x <= std::min(n - 1, static_cast<int>(cx + r) + 1); ++x) {
          int in = 0;
          for (int sy = 0; sy < 8; ++sy) {
            for (int sx = 0; sx < 8; ++sx) {
              const double dx = x + (sx + 0.5) / 8 - cx, dy = y + (sy + 0.5) / 8 - cy;
              in += dx * dx + dy * dy <= r * r;
            }
          }
          float& v = img[static_cast<size_t>(y) * n + x];
          v = static_cast<float>(v + (1.0 - v) * in / 64.0);
        }
      }
    }
  } else if (ty == "checker" || ty == "stripes") {
    img.assign(static_cast<size_t>(n) * n, 0.0f);
    std::vector<double> profile;
    if (ty == "stripes") {
      // Random-width stripes (a 1-D barcode): constant along the stripe direction only.
      double s = 0;
      while (s < n) {
        const double w = feat * std::exp(rng.uniform(std::log(0.2), std::log(1.5)));
        const double g = rng.uniform(-1, 1);
        for (int k = static_cast<int>(s); k < std::min<double>(n, s + w); ++k) profile.push_back(g);
        s += w;
      }
      profile.resize(n, 0.0);
    }
    const double period = std::max(2.0, static_cast<double>(n) / std::max(1L, std::lround(n / (2 * feat))));
    const double ca = std::cos(spec.stripe_angle), sa = std::sin(spec.stripe_angle);
    for (int y = 0; y < n; ++y) {
      for (int x = 0; x < n; ++x) {
        double acc = 0;
        // 4x4 supersampling per texel: anti-aliased edges, exact disc coverage.
        for (int sy = 0; sy < 4; ++sy) {
          for (int sx = 0; sx < 4; ++sx) {
            const double px = x + (sx + 0.5) / 4, py = y + (sy + 0.5) / 4;
            if (ty == "checker") {
              const int cx = static_cast<int>(std::floor(2 * px / period));
              const int cy = static_cast<int>(std::floor(2 * py / period));
              acc += ((cx + cy) & 1) ? 1.0 : -1.0;
            } else if (ty == "stripes") {
              double c = -px * sa + py * ca;
              c = std::fmod(c, static_cast<double>(n));
              if (c < 0) c += n;
              acc += profile[std::min(n - 1, static_cast<int>(c))];
            }
          }
        }
        acc /= 16.0;
        const size_t i = static_cast<size_t>(y) * n + x;
        img[i] = static_cast<float>(std::clamp(spec.mean + spec.contrast * 0.4 * acc, 0.0, 1.0));
      }
    }
  } else if (ty == "uniform") {
    img.assign(static_cast<size_t>(n) * n, static_cast<float>(spec.mean));
  } else if (ty == "image") {
    cv::Mat m = cv::imread(spec.file, cv::IMREAD_GRAYSCALE);
    if (m.empty()) return Status::Errorf("cannot read texture image '{}'", spec.file);
    int side = 1;
    while (side < std::max(m.cols, m.rows) && side < 4096) side *= 2;
    cv::Mat r;
    cv::resize(m, r, cv::Size(side, side), 0, 0, side < m.cols ? cv::INTER_AREA : cv::INTER_CUBIC);
    img.resize(static_cast<size_t>(side) * side);
    for (int y = 0; y < side; ++y) {
      for (int x = 0; x < side; ++x) img[static_cast<size_t>(y) * side + x] = r.at<uint8_t>(y, x) / 255.0f;
    }
    return fromImage(std::move(img), side, spec.texel_m);
  }
  return fromImage(std::move(img), n, spec.texel_m);
}

float Texture::sampleLevel(float u_m, float v_m, int level) const {
  const int n = size_ >> level;
  const float s = level_scale_[level];
  const float x = u_m * s - 0.5f, y = v_m * s - 0.5f;
  const int x0 = floorInt(x), y0 = floorInt(y);
  const float fx = x - x0, fy = y - y0;
  const int mask = n - 1;
  const int xa = x0 & mask;
  const uint16_t* row0 = q_levels_[level].data() + static_cast<size_t>(y0 & mask) * (n + 1);
  const uint16_t* row1 = row0 + n + 1;  // padded: no wrap for x + 1, y + 1
  const float a00 = row0[xa], a01 = row0[xa + 1], a10 = row1[xa], a11 = row1[xa + 1];
  const float a = a00 + fx * (a01 - a00);
  const float b = a10 + fx * (a11 - a10);
  return (a + fy * (b - a)) * (1.0f / 65535.0f);
}

float Texture::sample(float u_m, float v_m, float footprint_m) const {
  const float texels = footprint_m * inv_texel_;
  if (texels <= 1.0f) return sampleLevel(u_m, v_m, 0);
  // log2 from the float's exponent and a linear mantissa (|error| < 0.09 levels): cheaper than
  // std::log2 and smooth enough for the mip blend.
  uint32_t bits;
  std::memcpy(&bits, &texels, sizeof bits);
  const float e = static_cast<float>(static_cast<int>((bits >> 23) & 0xFF) - 127);
  bits = (bits & 0x007FFFFFu) | 0x3F800000u;
  float m;
  std::memcpy(&m, &bits, sizeof m);
  const float lod = e + (m - 1.0f);
  const int max_level = static_cast<int>(q_levels_.size()) - 1;
  if (lod >= static_cast<float>(max_level)) return q_levels_.back()[0] * (1.0f / 65535.0f);
  const int l0 = static_cast<int>(lod);
  const float f = lod - static_cast<float>(l0);
  const float a = sampleLevel(u_m, v_m, l0);
  const float b = sampleLevel(u_m, v_m, l0 + 1);
  return a + f * (b - a);
}

}  // namespace msvio::sim
