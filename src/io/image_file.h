#pragma once
/// @file Loading one image file of a dataset without trusting it (docs/formats.md, "Bad input"):
/// only regular files are opened (a directory, FIFO or device is an error at once, never a
/// blocking open), the size a PNG header claims is checked against the camera's sensor.yaml
/// resolution (or hard caps) before any pixel buffer is allocated (so is the size of JPEG, TIFF,
/// BMP, PNM, WebP, OpenEXR and Sun raster headers: readImageHeader), decoders never throw out of
/// here, and every failure comes back as a reason (libpng's or OpenCV's message where there is
/// one). Buffers are reused between frames but never keep an allocation far beyond the frame.

#include <cstddef>
#include <cstdint>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "png_gray8.h"

namespace msvio::io_detail {

/// Limits for images whose size no sensor.yaml fixes: 16384 px a side (beyond any camera a VIO
/// runs on) and 2^26 pixels (64 Mpx: 64 MB grey, 512 MB as 16-bit RGBA).
constexpr int kMaxImageSide = 16384;
constexpr int64_t kMaxImagePixels = int64_t{1} << 26;
/// The largest file read when the size is not known: 8 bytes a pixel (16-bit RGBA, stored) at
/// the pixel cap would be 512 MB; no real frame is a quarter of that.
constexpr size_t kMaxImageFileBytes = size_t{256} << 20;

/// Reads the whole regular file `path` into `bytes` (reused; shrunk when it held far more).
/// Returns "" on success, else why ("is a directory", "is larger than ...", strerror text).
std::string readRegularFile(const std::string& path, size_t max_bytes, std::vector<uint8_t>& bytes);

/// Releases `buf`'s allocation when it is more than twice `n` bytes and over 1 MiB, so that one
/// huge input does not stay resident for the rest of a run (same-sized frames keep reusing it).
void releaseIfOversized(std::vector<uint8_t>& buf, size_t n);
/// releaseIfOversized, then resize to `n`.
void fitBuffer(std::vector<uint8_t>& buf, size_t n);

struct PngHeader {
  int width = 0, height = 0;  ///< [px] as IHDR states (may be absurd: check before use)
  int bit_depth = 0, color_type = 0;
};
/// True when `data` starts with the PNG signature and an IHDR chunk; fills `h` (no CRC check).
bool readPngHeader(const uint8_t* data, size_t size, PngHeader& h);

/// The size a non-PNG image file's header states, read before any decoder sees the file.
struct ImageHeader {
  const char* format = "";    ///< "JPEG", "TIFF", "BMP", "PNM", "WebP", "OpenEXR", "Sun raster"
  int width = 0, height = 0;  ///< [px] as the header states; <= 0: no valid size found in it
};
/// True when `data` has the signature of a format whose header this reads: JPEG (the first
/// SOFn segment), TIFF and BigTIFF (the first IFD's ImageWidth and ImageLength), BMP, PNM (P1-P7
/// and PFM), WebP (VP8, VP8L, VP8X), OpenEXR (the first part's dataWindow) and Sun raster; fills
/// `h`, with width or height <= 0 when the header is truncated or gives no usable size. False
/// for any other data (PNG: readPngHeader; JPEG 2000, Radiance HDR, ...: not read here, only
/// the file-size bound applies before decoding). Reads only within [data, data + size).
bool readImageHeader(const uint8_t* data, size_t size, ImageHeader& h);

/// Why the chunk sequence of this PNG cannot be read: a chunk whose declared length runs past
/// the end of the data (truncated, or a length field that would make libpng allocate it), as
/// "truncated or damaged: chunk 'IDAT' at byte 41 declares 2000 bytes, 13 remain"; "" when
/// every chunk up to IEND (or the end) fits.
std::string pngChunkError(const uint8_t* data, size_t size);

/// Why libpng does not read this PNG (its own message, e.g. "IDAT: CRC error"), or "" when it
/// does. Allocates the decoded image, so call it only after the header size was checked.
std::string libpngError(const uint8_t* data, size_t size);

/// Decodes image files into cv::Mat: the 8-bit grey PNG fast path (png_gray8.h) where it
/// applies, else cv::imdecode.
class ImageLoader {
 public:
  struct Expect {
    int width = 0, height = 0;  ///< [px] the size the image must have; 0: only the hard caps
    std::string source;         ///< who says so, for messages ("cam0" -> "but cam0 says 752x480")
  };
  /// Decodes `path` into `out` with cv::imread flags `flags` (IMREAD_GRAYSCALE tries the fast
  /// path first). Returns "" on success, else why, phrased to follow "image <path> ": e.g.
  /// "cannot be decoded: libpng: IDAT: CRC error", "is 1000000x1000000 but cam0 says 752x480".
  /// Never throws. A size mismatch is reported from the header for the formats readPngHeader
  /// and readImageHeader read (a non-PNG's width and height may also be swapped there, as an
  /// EXIF orientation turns them; the decoded size is checked after), else after decoding.
  std::string load(const std::string& path, const Expect& expect, int flags, cv::Mat& out);

  PngGray8Reader& fastPath() { return png_; }
  /// Bytes held by the reused buffers (tests: no huge allocation stays after one huge file).
  size_t bufferBytes() const { return file_.capacity() + png_.bufferBytes(); }

 private:
  std::string decode(const Expect& expect, int flags, cv::Mat& out);

  std::vector<uint8_t> file_;  // the file's bytes (reused)
  PngGray8Reader png_;
};

}  // namespace msvio::io_detail
