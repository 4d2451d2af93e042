#include "png_gray8.h"

#include <zlib.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>

#include "image_file.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace msvio::io_detail {
namespace {

uint32_t be32(const uint8_t* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]};
}

bool isType(const uint8_t* p, const char* t) { return std::memcmp(p, t, 4) == 0; }

/// Ancillary chunks that do not change the 8-bit grey pixels cv::imread(IMREAD_GRAYSCALE /
/// UNCHANGED) returns. Any other chunk (tRNS, sBIT, gAMA, PLTE, ...) sends the file to OpenCV.
bool isHarmlessAncillary(const uint8_t* t) {
  for (const char* k : {"tEXt", "zTXt", "iTXt", "tIME", "pHYs"}) {
    if (isType(t, k)) return true;
  }
  return false;
}

/// Un-filters one row in place (PNG spec 9.2-9.4, one byte per pixel). `prev` is the row above
/// after un-filtering, or null for the first row (treated as zeros).
bool unfilterRow(int filter, uint8_t* row, const uint8_t* prev, int w) {
  switch (filter) {
    case 0:
      return true;
    case 1:
      for (int x = 1; x < w; ++x) row[x] = static_cast<uint8_t>(row[x] + row[x - 1]);
      return true;
    case 2:
      if (prev) {
        for (int x = 0; x < w; ++x) row[x] = static_cast<uint8_t>(row[x] + prev[x]);
      }
      return true;
    case 3:
      if (!prev) {
        for (int x = 1; x < w; ++x) row[x] = static_cast<uint8_t>(row[x] + (row[x - 1] >> 1));
        return true;
      }
      row[0] = static_cast<uint8_t>(row[0] + (prev[0] >> 1));
      for (int x = 1; x < w; ++x) row[x] = static_cast<uint8_t>(row[x] + ((row[x - 1] + prev[x]) >> 1));
      return true;
    case 4: {
      if (!prev) {  // Paeth with b = c = 0 predicts a: the Sub filter
        for (int x = 1; x < w; ++x) row[x] = static_cast<uint8_t>(row[x] + row[x - 1]);
        return true;
      }
      // The predictor's |b - c| does not depend on the left neighbour; the chain through `a`
      // is kept short (branch-free selects) because it is serial.
      int a = 0, c = 0;
      for (int x = 0; x < w; ++x) {
        const int b = prev[x];
        const int pa = std::abs(b - c), pb = std::abs(a - c), pc = std::abs(a + b - 2 * c);
        // Masks instead of ?: — on noisy images the choice is unpredictable, and mispredicted
        // branches cost more than the arithmetic.
        const int take_a = -static_cast<int>((pa <= pb) & (pa <= pc));
        const int take_b = -static_cast<int>(pb <= pc);
        const int pred = (a & take_a) | (~take_a & ((b & take_b) | (c & ~take_b)));
        a = static_cast<uint8_t>(row[x] + pred);
        row[x] = static_cast<uint8_t>(a);
        c = b;
      }
      return true;
    }
    default:
      return false;
  }
}

#if defined(__SSE2__)
/// Un-filters rows y0 .. y0+n-1 (n <= 16, y0 >= 1) of `out` in place, all filter types, sixteen
/// rows at once. One pixel's prediction needs the pixel to its left (a), above (b) and above
/// left (c), so along a row the work is a serial chain (Paeth: ~8 cycles a byte) — but pixel
/// (y, x) does not depend on row y+1, so row y0+k can run k pixels behind row y0+k-1: step j
/// treats pixel (y0+k, j-k) in lane k (int16; lanes 0-7 in one vector, 8-15 in another, two
/// chains that overlap). Then a = the lane's own previous result, b and c = the previous lane's
/// results one and two steps back (lane 0: the row above the group). Lanes outside their row
/// hold zeros, which is the PNG rule for a and c at x = 0. The arithmetic is the scalar
/// unfilterRow's, lane by lane; the bytes move in and out through skewed buffers (lane k of
/// step j = column j - k).
void unfilterGroup16(uint8_t* const* rows, const uint8_t* above, const int* filters, int n, int w,
                     std::vector<uint8_t>& skew_in, std::vector<uint8_t>& skew_out) {
  constexpr int kLanes = 16;
  const int steps = w + kLanes - 1;
  const size_t total = static_cast<size_t>(steps) * kLanes;
  skew_in.assign(total, 0);
  skew_out.resize(total);
  for (int k = 0; k < n; ++k) {
    const uint8_t* r = rows[k];
    uint8_t* dst = skew_in.data() + static_cast<size_t>(k) * kLanes + k;
    for (int x = 0; x < w; ++x) dst[static_cast<size_t>(x) * kLanes] = r[x];
  }
  int16_t lane_filter[kLanes];
  for (int k = 0; k < kLanes; ++k) lane_filter[k] = static_cast<int16_t>(k < n ? filters[k] : 0);
  struct Masks {
    __m128i sub, up, avg, paeth;
  };
  auto masksOf = [](const int16_t* lf) {
    const __m128i f = _mm_loadu_si128(reinterpret_cast<const __m128i*>(lf));
    return Masks{_mm_cmpeq_epi16(f, _mm_set1_epi16(1)), _mm_cmpeq_epi16(f, _mm_set1_epi16(2)),
                 _mm_cmpeq_epi16(f, _mm_set1_epi16(3)), _mm_cmpeq_epi16(f, _mm_set1_epi16(4))};
  };
  const Masks m_lo = masksOf(lane_filter), m_hi = masksOf(lane_filter + 8);
  const __m128i zero = _mm_setzero_si128(), ones = _mm_set1_epi16(-1), low_byte = _mm_set1_epi16(0xff);
  auto absolute = [&](__m128i v) { return _mm_max_epi16(v, _mm_sub_epi16(zero, v)); };
  auto step = [&](__m128i raw, __m128i a, __m128i b, __m128i c, const Masks& m) {
    const __m128i pa = absolute(_mm_sub_epi16(b, c));
    const __m128i pb = absolute(_mm_sub_epi16(a, c));
    const __m128i pc = absolute(_mm_sub_epi16(_mm_add_epi16(a, b), _mm_add_epi16(c, c)));
    // Paeth: a where pa <= pb and pa <= pc, else b where pb <= pc, else c.
    const __m128i take_a = _mm_andnot_si128(_mm_or_si128(_mm_cmpgt_epi16(pa, pb), _mm_cmpgt_epi16(pa, pc)), ones);
    const __m128i take_b = _mm_andnot_si128(_mm_cmpgt_epi16(pb, pc), ones);
    const __m128i paeth = _mm_or_si128(
        _mm_and_si128(take_a, a),
        _mm_andnot_si128(take_a, _mm_or_si128(_mm_and_si128(take_b, b), _mm_andnot_si128(take_b, c))));
    const __m128i avg = _mm_srli_epi16(_mm_add_epi16(a, b), 1);
    const __m128i pred = _mm_or_si128(_mm_or_si128(_mm_and_si128(m.sub, a), _mm_and_si128(m.up, b)),
                                      _mm_or_si128(_mm_and_si128(m.avg, avg), _mm_and_si128(m.paeth, paeth)));
    return _mm_and_si128(_mm_add_epi16(raw, pred), low_byte);
  };
  __m128i lo1 = zero, lo2 = zero, hi1 = zero, hi2 = zero;  // results of steps j-1 and j-2
  for (int j = 0; j < steps; ++j) {
    const __m128i raw =
        _mm_loadu_si128(reinterpret_cast<const __m128i*>(skew_in.data() + static_cast<size_t>(j) * kLanes));
    const int b0 = j < w ? above[j] : 0, c0 = j >= 1 && j - 1 < w ? above[j - 1] : 0;
    // Lane k's b, c: lane k-1 one and two steps back; lane 8's from lane 7 of the other vector.
    const __m128i b_lo = _mm_insert_epi16(_mm_slli_si128(lo1, 2), b0, 0);
    const __m128i c_lo = _mm_insert_epi16(_mm_slli_si128(lo2, 2), c0, 0);
    const __m128i b_hi = _mm_or_si128(_mm_slli_si128(hi1, 2), _mm_srli_si128(lo1, 14));
    const __m128i c_hi = _mm_or_si128(_mm_slli_si128(hi2, 2), _mm_srli_si128(lo2, 14));
    const __m128i r_lo = step(_mm_unpacklo_epi8(raw, zero), lo1, b_lo, c_lo, m_lo);
    const __m128i r_hi = step(_mm_unpackhi_epi8(raw, zero), hi1, b_hi, c_hi, m_hi);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(skew_out.data() + static_cast<size_t>(j) * kLanes),
                     _mm_packus_epi16(r_lo, r_hi));
    lo2 = lo1;
    lo1 = r_lo;
    hi2 = hi1;
    hi1 = r_hi;
  }
  for (int k = 0; k < n; ++k) {
    uint8_t* r = rows[k];
    const uint8_t* src = skew_out.data() + static_cast<size_t>(k) * kLanes + k;
    for (int x = 0; x < w; ++x) r[x] = src[static_cast<size_t>(x) * kLanes];
  }
}
#endif

}  // namespace

PngGray8Reader::Outcome PngGray8Reader::read(const std::string& path, cv::Mat& out) {
  if (!readRegularFile(path, kMaxImageFileBytes, file_).empty()) return Outcome::kUnsupported;
  return decode(file_.data(), file_.size(), out);
}

PngGray8Reader::Outcome PngGray8Reader::decode(const uint8_t* data, size_t size, cv::Mat& out) {
  static const uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (size < 8 + 25 || std::memcmp(data, kSignature, 8) != 0) return Outcome::kUnsupported;
  size_t pos = 8;
  int w = 0, h = 0;
  bool ended = false;
  releaseIfOversized(idat_, size);  // the IDAT payloads total less than `size`
  idat_.clear();
  while (pos + 12 <= size) {
    const uint32_t len = be32(data + pos);
    const uint8_t* type = data + pos + 4;
    const uint8_t* body = data + pos + 8;
    if (len > size - pos - 12) return Outcome::kUnsupported;  // truncated
    // Chunk CRC (over type and data): libpng rejects a critical chunk whose CRC is wrong, so a
    // damaged file gets the same verdict on both paths (zlib's crc32: +0.06 ms, ~10 %, per
    // EuRoC frame; docs/pipeline.md).
    if (static_cast<uint32_t>(crc32(0L, type, 4 + len)) != be32(body + len)) return Outcome::kUnsupported;
    if (pos == 8) {
      // IHDR first: 8-bit (depth 8), greyscale (colour type 0), deflate, standard filters,
      // not interlaced.
      if (!isType(type, "IHDR") || len != 13) return Outcome::kUnsupported;
      w = static_cast<int>(be32(body));
      h = static_cast<int>(be32(body + 4));
      if (w <= 0 || h <= 0 || w > kMaxImageSide || h > kMaxImageSide ||
          static_cast<int64_t>(w) * h > kMaxImagePixels) {
        return Outcome::kUnsupported;
      }
      if (body[8] != 8 || body[9] != 0 || body[10] != 0 || body[11] != 0 || body[12] != 0) return Outcome::kUnsupported;
    } else if (isType(type, "IDAT")) {
      idat_.insert(idat_.end(), body, body + len);
    } else if (isType(type, "IEND")) {
      ended = true;
      break;
    } else if (!isHarmlessAncillary(type)) {
      return Outcome::kUnsupported;
    }
    pos += 12 + static_cast<size_t>(len);
  }
  if (!ended || idat_.empty()) return Outcome::kUnsupported;

  const size_t stride = static_cast<size_t>(w) + 1;
  // deflate expands at most ~1032:1 (RFC 1951: 258-byte matches coded in 2 bits): compressed
  // data too short for the header's size is a damaged or hostile file, refused before the
  // allocation it would cause.
  if (stride * static_cast<size_t>(h) / 1032 > idat_.size() + 64) return Outcome::kUnsupported;
  fitBuffer(inflated_, stride * static_cast<size_t>(h));
  z_stream zs{};
  if (inflateInit(&zs) != Z_OK) return Outcome::kUnsupported;
  zs.next_in = idat_.data();
  zs.avail_in = static_cast<uInt>(idat_.size());
  zs.next_out = inflated_.data();
  zs.avail_out = static_cast<uInt>(inflated_.size());
  const int rc = inflate(&zs, Z_FINISH);
  const bool complete = rc == Z_STREAM_END && zs.avail_out == 0;
  inflateEnd(&zs);
  if (!complete) return Outcome::kUnsupported;  // damaged, short or with extra data: OpenCV decides

  for (int y = 0; y < h; ++y) {
    if (inflated_[stride * static_cast<size_t>(y)] > 4) return Outcome::kUnsupported;  // unknown filter type
  }
  if (out.u != nullptr && out.u->refcount > 1) out.release();  // never write into a shared image
  out.create(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y) {
    const uint8_t* src = inflated_.data() + stride * static_cast<size_t>(y);
    std::memcpy(out.ptr<uint8_t>(y), src + 1, static_cast<size_t>(w));
    ++filter_counts_[src[0]];
  }
  auto filterOf = [&](int y) { return static_cast<int>(inflated_[stride * static_cast<size_t>(y)]); };
  (void)unfilterRow(filterOf(0), out.ptr<uint8_t>(0), nullptr, w);
#if defined(__SSE2__)
  for (int y = 1; y < h; y += 16) {
    const int n = std::min(16, h - y);
    uint8_t* rows[16];
    int filters[16];
    for (int k = 0; k < n; ++k) {
      rows[k] = out.ptr<uint8_t>(y + k);
      filters[k] = filterOf(y + k);
    }
    unfilterGroup16(rows, out.ptr<uint8_t>(y - 1), filters, n, w, skew_in_, skew_out_);
  }
#else
  for (int y = 1; y < h; ++y) (void)unfilterRow(filterOf(y), out.ptr<uint8_t>(y), out.ptr<uint8_t>(y - 1), w);
#endif
  return Outcome::kDecoded;
}

}  // namespace msvio::io_detail
