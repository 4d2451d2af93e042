// CLAHE with cv::CLAHE's results (thesis 3.1.4); see clahe.h and docs/frontend.md.

#include "msvio/frontend/clahe.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace msvio {

namespace {
constexpr int kBins = 256;
}  // namespace

Clahe::Clahe(double clip_limit, int tiles) : clip_limit_(clip_limit), tiles_(std::max(tiles, 1)) {}

void Clahe::prepareColumns(int width, int height) {
  width_ = width;
  height_ = height;
  tile_w_ = width / tiles_;
  tile_h_ = height / tiles_;
  lut_.assign(static_cast<size_t>(tiles_) * static_cast<size_t>(tiles_) * kBins, 0.f);
  xa_.resize(static_cast<size_t>(width));
  xa1_.resize(static_cast<size_t>(width));
  runs_.clear();
  // Column x lies between the centres of tile columns floor(x / w_t - 1/2) and the next one
  // (clamped at the image sides); the weights in float, as cv::CLAHE computes them.
  const float inv_tw = 1.0f / static_cast<float>(tile_w_);
  for (int x = 0; x < width; ++x) {
    const float txf = static_cast<float>(x) * inv_tw - 0.5f;
    const int tx1 = static_cast<int>(std::floor(txf));
    xa_[static_cast<size_t>(x)] = txf - static_cast<float>(tx1);
    xa1_[static_cast<size_t>(x)] = 1.0f - xa_[static_cast<size_t>(x)];
    const int lo = std::max(tx1, 0), hi = std::min(tx1 + 1, tiles_ - 1);
    if (runs_.empty() || runs_.back().tile_lo != lo || runs_.back().tile_hi != hi) {
      runs_.push_back({x, x + 1, lo, hi});
    } else {
      runs_.back().x_end = x + 1;
    }
  }
}

void Clahe::computeLuts(const cv::Mat& src) {
  const int area = tile_w_ * tile_h_;
  // The clip limit in pixels per bin and the cumulative-histogram scale, with cv::CLAHE's
  // types (double, truncated to int, at least 1; float).
  int clip = 0;
  if (clip_limit_ > 0.0) clip = std::max(static_cast<int>(clip_limit_ * area / kBins), 1);
  const float lut_scale = static_cast<float>(kBins - 1) / static_cast<float>(area);
  // Four interleaved partial histograms: consecutive equal pixels would otherwise wait for
  // each other's increment (integer sums: the same counts).
  int part[4][kBins];
  int hist[kBins];
  for (int ty = 0; ty < tiles_; ++ty) {
    for (int tx = 0; tx < tiles_; ++tx) {
      std::fill(&part[0][0], &part[0][0] + 4 * kBins, 0);
      for (int y = ty * tile_h_; y < (ty + 1) * tile_h_; ++y) {
        const uint8_t* p = src.ptr<uint8_t>(y) + tx * tile_w_;
        int x = 0;
        for (; x + 4 <= tile_w_; x += 4) {
          ++part[0][p[x]];
          ++part[1][p[x + 1]];
          ++part[2][p[x + 2]];
          ++part[3][p[x + 3]];
        }
        for (; x < tile_w_; ++x) ++part[0][p[x]];
      }
      for (int i = 0; i < kBins; ++i) hist[i] = part[0][i] + part[1][i] + part[2][i] + part[3][i];
      if (clip > 0) {
        // Clip, then hand the clipped pixels back: evenly, and the remainder one each to every
        // (256 / remainder)-th bin from the first.
        int clipped = 0;
        for (int& h : hist) {
          if (h > clip) {
            clipped += h - clip;
            h = clip;
          }
        }
        const int batch = clipped / kBins;
        int residual = clipped - batch * kBins;
        for (int& h : hist) h += batch;
        if (residual != 0) {
          const int step = std::max(kBins / residual, 1);
          for (int i = 0; i < kBins && residual > 0; i += step, --residual) ++hist[i];
        }
      }
      float* lut = lut_.data() + static_cast<size_t>(ty * tiles_ + tx) * kBins;
      int sum = 0;
      for (int i = 0; i < kBins; ++i) {
        sum += hist[i];
        lut[i] = static_cast<float>(cv::saturate_cast<uint8_t>(static_cast<float>(sum) * lut_scale));
      }
    }
  }
}

void Clahe::apply(const cv::Mat& src, cv::Mat& dst) {
  if (src.type() != CV_8UC1 || src.cols % tiles_ != 0 || src.rows % tiles_ != 0 || src.cols < tiles_ ||
      src.rows < tiles_) {
    if (!fallback_) fallback_ = cv::createCLAHE(clip_limit_, cv::Size(tiles_, tiles_));
    fallback_->apply(src, dst);
    return;
  }
  if (src.cols != width_ || src.rows != height_) prepareColumns(src.cols, src.rows);
  dst.create(src.rows, src.cols, CV_8UC1);
  computeLuts(src);
  // Bilinear interpolation between the four nearest tiles' mappings, the same float
  // expression as cv::CLAHE (no FMA contraction in ISO C++ mode), rounded to nearest.
  const float inv_th = 1.0f / static_cast<float>(tile_h_);
  const float* xa = xa_.data();
  const float* xa1 = xa1_.data();
  for (int y = 0; y < src.rows; ++y) {
    const float tyf = static_cast<float>(y) * inv_th - 0.5f;
    const int ty1 = static_cast<int>(std::floor(tyf));
    const float ya = tyf - static_cast<float>(ty1), ya1 = 1.0f - ya;
    const int lo = std::max(ty1, 0), hi = std::min(ty1 + 1, tiles_ - 1);
    const float* plane1 = lut_.data() + static_cast<size_t>(lo * tiles_) * kBins;
    const float* plane2 = lut_.data() + static_cast<size_t>(hi * tiles_) * kBins;
    const uint8_t* __restrict__ s = src.ptr<uint8_t>(y);
    uint8_t* __restrict__ d = dst.ptr<uint8_t>(y);
    for (const ColumnRun& r : runs_) {
      const float* __restrict__ a1 = plane1 + r.tile_lo * kBins;
      const float* __restrict__ b1 = plane1 + r.tile_hi * kBins;
      const float* __restrict__ a2 = plane2 + r.tile_lo * kBins;
      const float* __restrict__ b2 = plane2 + r.tile_hi * kBins;
      int x = r.x_begin;
#if defined(__SSE2__)
      // Four pixels at a time: the same float operations lane by lane; _mm_cvtps_epi32 rounds
      // to nearest even like cvRound (both follow MXCSR), the two packs saturate to 0..255 like
      // saturate_cast<uchar>(int).
      const __m128 vya = _mm_set1_ps(ya), vya1 = _mm_set1_ps(ya1);
      for (; x + 8 <= r.x_end; x += 8) {
        __m128i out[2];
        for (int h = 0; h < 2; ++h) {
          const int x0 = x + 4 * h;
          const int v0 = s[x0], v1 = s[x0 + 1], v2 = s[x0 + 2], v3 = s[x0 + 3];
          const __m128 la1 = _mm_setr_ps(a1[v0], a1[v1], a1[v2], a1[v3]);
          const __m128 lb1 = _mm_setr_ps(b1[v0], b1[v1], b1[v2], b1[v3]);
          const __m128 la2 = _mm_setr_ps(a2[v0], a2[v1], a2[v2], a2[v3]);
          const __m128 lb2 = _mm_setr_ps(b2[v0], b2[v1], b2[v2], b2[v3]);
          const __m128 wa = _mm_loadu_ps(xa + x0), wa1 = _mm_loadu_ps(xa1 + x0);
          const __m128 top = _mm_mul_ps(_mm_add_ps(_mm_mul_ps(la1, wa1), _mm_mul_ps(lb1, wa)), vya1);
          const __m128 bottom = _mm_mul_ps(_mm_add_ps(_mm_mul_ps(la2, wa1), _mm_mul_ps(lb2, wa)), vya);
          out[h] = _mm_cvtps_epi32(_mm_add_ps(top, bottom));
        }
        const __m128i px = _mm_packus_epi16(_mm_packs_epi32(out[0], out[1]), _mm_setzero_si128());
        _mm_storel_epi64(reinterpret_cast<__m128i*>(d + x), px);
      }
#endif
      for (; x < r.x_end; ++x) {
        const int v = s[x];
        const float res = (a1[v] * xa1[x] + b1[v] * xa[x]) * ya1 + (a2[v] * xa1[x] + b2[v] * xa[x]) * ya;
        d[x] = cv::saturate_cast<uint8_t>(res);
      }
    }
  }
}

}  // namespace msvio
