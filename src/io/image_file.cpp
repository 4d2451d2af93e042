#include "image_file.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <png.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <exception>
#include <new>
#include <opencv2/imgcodecs.hpp>
#include <system_error>

namespace msvio::io_detail {
namespace {

uint32_t be32(const uint8_t* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]};
}

std::string errnoText(int e) { return std::error_code(e, std::generic_category()).message(); }

/// Closes a file descriptor on every return path.
class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }

 private:
  int fd_;
};

}  // namespace

void releaseIfOversized(std::vector<uint8_t>& buf, size_t n) {
  constexpr size_t kKeep = size_t{1} << 20;
  if (buf.capacity() > kKeep && buf.capacity() / 2 > n) std::vector<uint8_t>().swap(buf);
}

void fitBuffer(std::vector<uint8_t>& buf, size_t n) {
  releaseIfOversized(buf, n);
  buf.resize(n);
}

std::string readRegularFile(const std::string& path, size_t max_bytes, std::vector<uint8_t>& bytes) {
  // O_NONBLOCK: opening a FIFO for reading would otherwise wait for a writer forever; on a
  // regular file it changes nothing. The type is then checked on the open descriptor (no
  // window between a stat and the open).
  Fd fd(::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC));
  if (fd.get() < 0) return "cannot be opened: " + errnoText(errno);
  struct stat st;
  if (::fstat(fd.get(), &st) != 0) return "cannot be examined: " + errnoText(errno);
  if (S_ISDIR(st.st_mode)) return "is a directory, not an image file";
  if (!S_ISREG(st.st_mode)) return "is not a regular file (a FIFO, device or socket)";
  if (st.st_size <= 0) return "cannot be decoded: the file is empty";
  const auto size = static_cast<uint64_t>(st.st_size);
  if (size > max_bytes) {
    return fmt::format("is {} bytes, more than the {} bytes an image of the expected size can take", size,
                       max_bytes);
  }
  fitBuffer(bytes, static_cast<size_t>(size));
  size_t got = 0;
  while (got < bytes.size()) {
    const ssize_t r = ::read(fd.get(), bytes.data() + got, bytes.size() - got);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return "cannot be read: " + errnoText(errno);
    if (r == 0) break;  // shrank since fstat: decode what is there (the decoder sees a truncation)
    got += static_cast<size_t>(r);
  }
  bytes.resize(got);
  return "";
}

bool readPngHeader(const uint8_t* data, size_t size, PngHeader& h) {
  static const uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (size < 8 + 8 + 13 || std::memcmp(data, kSignature, 8) != 0) return false;
  if (be32(data + 8) != 13 || std::memcmp(data + 12, "IHDR", 4) != 0) return false;
  // PNG limits both to 2^31 - 1; larger values are as invalid as 0 (the caller rejects <= 0).
  const uint32_t w = be32(data + 16), hgt = be32(data + 20);
  h.width = w > 0x7fffffffu ? -1 : static_cast<int>(w);
  h.height = hgt > 0x7fffffffu ? -1 : static_cast<int>(hgt);
  h.bit_depth = data[24];
  h.color_type = data[25];
  return true;
}

std::string pngChunkError(const uint8_t* data, size_t size) {
  size_t pos = 8;
  while (pos + 8 <= size) {
    const uint32_t len = be32(data + pos);
    const size_t left = size - pos - 8;  // bytes after this chunk's length and type
    if (len > left || left - len < 4) {
      std::string type(reinterpret_cast<const char*>(data + pos + 4), 4);
      for (char& c : type) {
        if (c < 32 || c > 126) c = '?';
      }
      return fmt::format("truncated or damaged: chunk '{}' at byte {} declares {} bytes, {} remain", type, pos,
                         len, left >= 4 ? left - 4 : 0);
    }
    if (std::memcmp(data + pos + 4, "IEND", 4) == 0) break;
    pos += 12 + static_cast<size_t>(len);
  }
  return "";
}

std::string libpngError(const uint8_t* data, size_t size) {
  png_image img;
  std::memset(&img, 0, sizeof img);
  img.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&img, data, size)) return std::string("libpng: ") + img.message;
  img.format = PNG_FORMAT_GRAY;  // the smallest buffer; the error, if any, does not depend on it
  std::vector<uint8_t> pixels(PNG_IMAGE_SIZE(img));
  if (!png_image_finish_read(&img, nullptr, pixels.data(), 0, nullptr)) {
    return std::string("libpng: ") + img.message;
  }
  return "";
}

std::string ImageLoader::load(const std::string& path, const Expect& expect, int flags, cv::Mat& out) {
  // Decoders report through exceptions too (cv::imdecode's size asserts, bad_alloc): none may
  // leave here, because the caller may be a prefetch thread where it would end the process.
  try {
    size_t max_bytes = kMaxImageFileBytes;
    if (expect.width > 0 && expect.height > 0) {
      const size_t need = 8 * (static_cast<size_t>(expect.width) + 1) * static_cast<size_t>(expect.height);
      max_bytes = std::min(max_bytes, need + (size_t{1} << 20));  // + ancillary chunks
    }
    const std::string why = readRegularFile(path, max_bytes, file_);
    if (!why.empty()) return why;
    return decode(expect, flags, out);
  } catch (const cv::Exception& e) {
    return "cannot be decoded: OpenCV: " + e.err;
  } catch (const std::bad_alloc&) {
    return "cannot be decoded: out of memory";
  } catch (const std::exception& e) {
    return std::string("cannot be decoded: ") + e.what();
  }
}

std::string ImageLoader::decode(const Expect& expect, int flags, cv::Mat& out) {
  const uint8_t* data = file_.data();
  const size_t size = file_.size();
  PngHeader h;
  const bool is_png = readPngHeader(data, size, h);
  if (is_png) {
    // Checked before anything the size implies is allocated: a 74-byte file may claim 10^6 x
    // 10^6 pixels.
    if (h.width <= 0 || h.height <= 0) {
      return fmt::format("cannot be decoded: the PNG header gives an invalid size {}x{}", h.width, h.height);
    }
    if (expect.width > 0 && (h.width != expect.width || h.height != expect.height)) {
      return fmt::format("is {}x{} but {} says {}x{}", h.width, h.height, expect.source, expect.width,
                         expect.height);
    }
    if (h.width > kMaxImageSide || h.height > kMaxImageSide ||
        static_cast<int64_t>(h.width) * h.height > kMaxImagePixels) {
      return fmt::format("is {}x{} (PNG header): beyond the limits of {} px a side and {} pixels", h.width,
                         h.height, kMaxImageSide, kMaxImagePixels);
    }
    if (flags == cv::IMREAD_GRAYSCALE && png_.decode(data, size, out) == PngGray8Reader::Outcome::kDecoded) {
      return "";
    }
    // libpng allocates a chunk's declared length before reading it (found by fuzz_png: an
    // 84-byte file whose tEXt claims 1.9 GB); such a file fails there anyway.
    if (std::string why = pngChunkError(data, size); !why.empty()) return "cannot be decoded: " + why;
  }
  out = cv::imdecode(cv::Mat(1, static_cast<int>(size), CV_8UC1, const_cast<uint8_t*>(data)), flags);
  if (!out.empty()) return "";
  if (is_png) {
    const std::string why = libpngError(data, size);
    return "cannot be decoded: " + (why.empty() ? std::string("OpenCV rejects it") : why);
  }
  return "cannot be decoded: not a PNG, and no OpenCV decoder reads it";
}

}  // namespace msvio::io_detail
