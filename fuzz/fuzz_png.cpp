// libFuzzer target: the 8-bit grey PNG fast path (src/io/png_gray8.h) and the image loader
// around it (src/io/image_file.h). Byte 0: bit 0 recomputes every chunk CRC first (so that
// mutations get past the CRC check to the inflate and un-filter code), bit 1 loads through
// ImageLoader with the size known (16x12) instead of the hard caps. Invariants: when the fast
// path decodes and OpenCV decodes too, the pixels are identical; the loader never throws and, with the size
// known, gives only that size; no allocation beyond the caps (libFuzzer's -malloc_limit_mb).
#include <zlib.h>

#include <cstdint>
#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "../src/io/image_file.h"
#include "../src/io/png_gray8.h"
#include "fuzz_util.h"

namespace {

/// Rewrites each chunk's CRC to the right value, as far as the chunk structure parses.
void fixCrcs(std::vector<uint8_t>& png) {
  size_t pos = 8;
  while (pos + 12 <= png.size()) {
    const uint32_t len = (uint32_t{png[pos]} << 24) | (uint32_t{png[pos + 1]} << 16) |
                         (uint32_t{png[pos + 2]} << 8) | uint32_t{png[pos + 3]};
    if (len > png.size() - pos - 12) return;
    const uint32_t crc = static_cast<uint32_t>(crc32(0L, png.data() + pos + 4, 4 + len));
    uint8_t* at = png.data() + pos + 8 + len;
    for (int k = 0; k < 4; ++k) at[k] = static_cast<uint8_t>(crc >> (24 - 8 * k));
    pos += 12 + len;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const uint8_t flags = data[0];
  std::vector<uint8_t> png(data + 1, data + size);
  if (flags & 1) fixCrcs(png);

  static msvio::io_detail::PngGray8Reader reader;
  cv::Mat fast;
  if (reader.decode(png.data(), png.size(), fast) == msvio::io_detail::PngGray8Reader::Outcome::kDecoded) {
    MSVIO_FUZZ_CHECK(fast.type() == CV_8UC1 && !fast.empty());
    const cv::Mat ref =
        cv::imdecode(cv::Mat(1, static_cast<int>(png.size()), CV_8UC1, png.data()), cv::IMREAD_GRAYSCALE);
    if (!ref.empty()) {
      MSVIO_FUZZ_CHECK(ref.size() == fast.size() && ref.type() == fast.type());
      MSVIO_FUZZ_CHECK(cv::countNonZero(ref != fast) == 0);
    }
  }
  // The loader on a file. Only PNGs: for other formats the size is OpenCV's to check
  // (docs/formats.md), and libFuzzer would report OpenCV's own 2^30-pixel cap as an OOM.
  static const uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (png.size() < 8 || std::memcmp(png.data(), kSignature, 8) != 0) return 0;
  static msvio::io_detail::ImageLoader loader;
  const auto path = msvio::fuzz::scratch() / "image.png";
  msvio::fuzz::writeBytes(path, png.data(), png.size());
  msvio::io_detail::ImageLoader::Expect expect;
  if (flags & 2) expect = {16, 12, "cam0"};
  cv::Mat out;
  const std::string why =
      loader.load(path.string(), expect, (flags & 4) ? cv::IMREAD_UNCHANGED : cv::IMREAD_GRAYSCALE, out);
  if (why.empty()) {
    MSVIO_FUZZ_CHECK(!out.empty());
    if (flags & 2) MSVIO_FUZZ_CHECK(out.cols == 16 && out.rows == 12);  // the header was checked
  }
  return 0;
}
