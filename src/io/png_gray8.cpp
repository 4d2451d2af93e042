#include "png_gray8.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>

#include <zlib.h>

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

}  // namespace

PngGray8Reader::Outcome PngGray8Reader::read(const std::string& path, cv::Mat& out) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) return Outcome::kUnsupported;
  if (std::fseek(f.get(), 0, SEEK_END) != 0) return Outcome::kUnsupported;
  const long size = std::ftell(f.get());
  if (size <= 0 || std::fseek(f.get(), 0, SEEK_SET) != 0) return Outcome::kUnsupported;
  file_.resize(static_cast<size_t>(size));
  if (std::fread(file_.data(), 1, file_.size(), f.get()) != file_.size()) return Outcome::kUnsupported;
  return decode(file_.data(), file_.size(), out);
}

PngGray8Reader::Outcome PngGray8Reader::decode(const uint8_t* data, size_t size, cv::Mat& out) {
  static const uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (size < 8 + 25 || std::memcmp(data, kSignature, 8) != 0) return Outcome::kUnsupported;
  size_t pos = 8;
  int w = 0, h = 0;
  bool ended = false;
  idat_.clear();
  while (pos + 12 <= size) {
    const uint32_t len = be32(data + pos);
    const uint8_t* type = data + pos + 4;
    const uint8_t* body = data + pos + 8;
    if (len > size - pos - 12) return Outcome::kUnsupported;  // truncated
    if (pos == 8) {
      // IHDR first: 8-bit (depth 8), greyscale (colour type 0), deflate, standard filters,
      // not interlaced.
      if (!isType(type, "IHDR") || len != 13) return Outcome::kUnsupported;
      w = static_cast<int>(be32(body));
      h = static_cast<int>(be32(body + 4));
      if (w <= 0 || h <= 0 || w > (1 << 15) || h > (1 << 15)) return Outcome::kUnsupported;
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
  inflated_.resize(stride * static_cast<size_t>(h));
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

  if (out.u != nullptr && out.u->refcount > 1) out.release();  // never write into a shared image
  out.create(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y) {
    const uint8_t* src = inflated_.data() + stride * static_cast<size_t>(y);
    uint8_t* row = out.ptr<uint8_t>(y);
    std::memcpy(row, src + 1, static_cast<size_t>(w));
    const int filter = src[0];
    if (!unfilterRow(filter, row, y > 0 ? out.ptr<uint8_t>(y - 1) : nullptr, w)) return Outcome::kUnsupported;
    ++filter_counts_[filter];
  }
  return Outcome::kDecoded;
}

}  // namespace msvio::io_detail
