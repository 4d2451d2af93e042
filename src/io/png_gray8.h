#pragma once
/// @file A fast path for the one image format that datasets here are made of: 8-bit greyscale,
/// non-interlaced PNG (EuRoC/ASL, TUM-VI and `msvio sim` cameras). libpng un-filters such rows
/// one byte at a time through a generic routine (Paeth, the filter encoders pick for camera
/// images, takes ~2 ms per 752×480 frame there); this reader inflates with zlib into a reused
/// buffer and un-filters sixteen rows at once (a wavefront: row y+1 runs one pixel behind row y,
/// in SIMD lanes; plain loops without SSE2), giving pixels identical to cv::imread. Anything
/// else (colour, 16-bit, palette, interlaced, unknown chunks, damage including a wrong chunk
/// CRC) returns kUnsupported and the caller falls back to OpenCV, so errors keep OpenCV's
/// behaviour (image_file.h adds libpng's reason). A header over the image_file.h caps, or
/// compressed data too short for the size it claims, is refused before any pixel allocation.

#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace msvio::io_detail {

class PngGray8Reader {
 public:
  enum class Outcome { kDecoded, kUnsupported };

  /// Decodes `path` into `out` (CV_8UC1; its buffer is reused when it has the size and type and
  /// is not shared, else allocated). kUnsupported: not an 8-bit grey PNG this reader handles,
  /// unreadable or damaged; `out` is then unspecified.
  Outcome read(const std::string& path, cv::Mat& out);
  /// The same from PNG bytes in memory.
  Outcome decode(const uint8_t* data, size_t size, cv::Mat& out);

  /// Rows seen per PNG filter type (0 None, 1 Sub, 2 Up, 3 Average, 4 Paeth), for tests.
  const uint64_t* filterCounts() const { return filter_counts_; }
  /// Bytes held by the reused buffers.
  size_t bufferBytes() const {
    return file_.capacity() + idat_.capacity() + inflated_.capacity() + skew_in_.capacity() +
           skew_out_.capacity();
  }

 private:
  std::vector<uint8_t> file_;      // the file's bytes (reused)
  std::vector<uint8_t> idat_;      // concatenated IDAT payloads (reused)
  std::vector<uint8_t> inflated_;  // filtered rows: height × (1 + width) (reused)
  std::vector<uint8_t> skew_in_, skew_out_;  // eight rows, skewed for the wavefront un-filter
  uint64_t filter_counts_[5] = {0, 0, 0, 0, 0};
};

}  // namespace msvio::io_detail
