#include "image_file.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <png.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <climits>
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

uint32_t le32(const uint8_t* p) {
  return (uint32_t{p[3]} << 24) | (uint32_t{p[2]} << 16) | (uint32_t{p[1]} << 8) | uint32_t{p[0]};
}
uint32_t be16(const uint8_t* p) { return (uint32_t{p[0]} << 8) | uint32_t{p[1]}; }
uint32_t le16(const uint8_t* p) { return (uint32_t{p[1]} << 8) | uint32_t{p[0]}; }

/// A header's unsigned size as an int: 0 stays 0 (invalid), values beyond int become -1.
int sideOf(uint64_t v) { return v > 0x7fffffffu ? -1 : static_cast<int>(v); }

/// JPEG: the first SOFn segment's height and width, walking the marker segments as libjpeg does
/// (bytes before a marker and 0xFF fill bytes are skipped).
void jpegSize(const uint8_t* d, size_t n, ImageHeader& h) {
  size_t pos = 2;
  while (pos < n) {
    if (d[pos] != 0xFF) {
      ++pos;  // garbage between segments (libjpeg: "extraneous bytes before marker")
      continue;
    }
    while (pos < n && d[pos] == 0xFF) ++pos;  // fill bytes
    if (pos >= n) return;
    const uint8_t m = d[pos++];
    if (m == 0x00 || m == 0x01 || m == 0xD8 || (m >= 0xD0 && m <= 0xD7)) continue;  // no length
    if (m == 0xD9 || m == 0xDA) return;  // EOI or the scan before any frame header
    if (pos + 2 > n) return;
    const size_t len = be16(d + pos);
    if (len < 2) return;
    const bool sof = m >= 0xC0 && m <= 0xCF && m != 0xC4 && m != 0xC8 && m != 0xCC;
    if (sof) {
      if (len < 8 || pos + 7 > n) return;
      h.height = static_cast<int>(be16(d + pos + 3));
      h.width = static_cast<int>(be16(d + pos + 5));
      return;
    }
    pos += len;
  }
}

/// TIFF / BigTIFF: ImageWidth (256) and ImageLength (257) of the first IFD.
void tiffSize(const uint8_t* d, size_t n, ImageHeader& h) {
  const bool le = d[0] == 'I';
  auto u16 = [&](size_t at) -> uint64_t { return le ? le16(d + at) : be16(d + at); };
  auto u32 = [&](size_t at) -> uint64_t { return le ? le32(d + at) : be32(d + at); };
  auto u64 = [&](size_t at) -> uint64_t {
    return le ? (u32(at + 4) << 32) | u32(at) : (u32(at) << 32) | u32(at + 4);
  };
  const bool big = u16(2) == 43;
  uint64_t ifd = 0, count = 0;
  size_t entry = 12, first = 0;
  if (big) {
    if (n < 16 || u16(4) != 8) return;
    ifd = u64(8);
    if (ifd > n || n - ifd < 8) return;
    count = u64(static_cast<size_t>(ifd));
    entry = 20;
    first = static_cast<size_t>(ifd) + 8;
  } else {
    ifd = u32(4);
    if (ifd > n || n - ifd < 2) return;
    count = u16(static_cast<size_t>(ifd));
    first = static_cast<size_t>(ifd) + 2;
  }
  uint64_t w = 0, hgt = 0;
  for (uint64_t i = 0; i < count; ++i) {
    if (first > n || (n - first) / entry <= i) break;  // entry i runs past the end
    const size_t e = first + static_cast<size_t>(i) * entry;
    const uint64_t tag = u16(e), type = u16(e + 2);
    const size_t value = e + (big ? 12 : 8);
    uint64_t v = 0;
    if (type == 3) {
      v = u16(value);  // SHORT (left-justified in the value field)
    } else if (type == 4) {
      v = u32(value);  // LONG
    } else if (type == 16 && big) {
      v = u64(value);  // LONG8
    } else {
      continue;
    }
    if (tag == 256) w = v;
    if (tag == 257) hgt = v;
  }
  h.width = sideOf(w);
  h.height = sideOf(hgt);
}

/// PNM (P1-P6, PAM P7, PFM Pf/PF): the ASCII width and height after the magic.
void pnmSize(const uint8_t* d, size_t n, ImageHeader& h) {
  size_t pos = 2;
  // The next decimal token, skipping blanks and '#' comments; false when there is none.
  auto number = [&](uint64_t& out) {
    while (pos < n) {
      if (d[pos] == '#') {
        while (pos < n && d[pos] != '\n' && d[pos] != '\r') ++pos;
      } else if (std::isspace(d[pos])) {
        ++pos;
      } else {
        break;
      }
    }
    if (pos >= n || !std::isdigit(d[pos])) return false;
    out = 0;
    while (pos < n && std::isdigit(d[pos])) {
      out = std::min<uint64_t>(out * 10 + static_cast<uint64_t>(d[pos] - '0'), uint64_t{1} << 40);
      ++pos;
    }
    return true;
  };
  uint64_t w = 0, hgt = 0;
  if (d[1] == '7') {  // PAM: "WIDTH n" and "HEIGHT n" lines up to ENDHDR
    const std::string text(reinterpret_cast<const char*>(d), std::min<size_t>(n, 4096));
    for (const char* key : {"\nWIDTH", "\nHEIGHT"}) {
      const size_t at = text.find(key);
      if (at == std::string::npos || at > text.find("ENDHDR")) return;
      pos = at + std::strlen(key);
      if (!number(key[1] == 'W' ? w : hgt)) return;
    }
  } else if (!number(w) || !number(hgt)) {
    return;
  }
  h.width = sideOf(w);
  h.height = sideOf(hgt);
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

bool readImageHeader(const uint8_t* d, size_t n, ImageHeader& h) {
  h = ImageHeader{};
  if (n >= 3 && d[0] == 0xFF && d[1] == 0xD8 && d[2] == 0xFF) {
    h.format = "JPEG";
    jpegSize(d, n, h);
  } else if (n >= 8 && ((d[0] == 'I' && d[1] == 'I' && (d[2] == 42 || d[2] == 43) && d[3] == 0) ||
                        (d[0] == 'M' && d[1] == 'M' && d[2] == 0 && (d[3] == 42 || d[3] == 43)))) {
    h.format = "TIFF";
    tiffSize(d, n, h);
  } else if (n >= 2 && d[0] == 'B' && d[1] == 'M') {
    h.format = "BMP";
    if (n < 26) return true;
    const uint32_t header = le32(d + 14);
    if (header == 12) {  // OS/2 BITMAPCOREHEADER: 16-bit sizes
      h.width = static_cast<int>(le16(d + 18));
      h.height = static_cast<int>(le16(d + 20));
    } else {  // BITMAPINFOHEADER and later: signed 32-bit, a negative height is top-down
      const auto w = static_cast<int32_t>(le32(d + 18));
      const auto hgt = static_cast<int32_t>(le32(d + 22));
      h.width = w;
      h.height = hgt == INT32_MIN ? -1 : (hgt < 0 ? -hgt : hgt);
    }
  } else if (n >= 3 && d[0] == 'P' && ((d[1] >= '1' && d[1] <= '7') || d[1] == 'f' || d[1] == 'F') &&
             std::isspace(d[2])) {
    h.format = "PNM";
    pnmSize(d, n, h);
  } else if (n >= 16 && std::memcmp(d, "RIFF", 4) == 0 && std::memcmp(d + 8, "WEBP", 4) == 0) {
    h.format = "WebP";
    if (std::memcmp(d + 12, "VP8 ", 4) == 0 && n >= 30 && d[23] == 0x9d && d[24] == 0x01 && d[25] == 0x2a) {
      h.width = static_cast<int>(le16(d + 26) & 0x3fff);
      h.height = static_cast<int>(le16(d + 28) & 0x3fff);
    } else if (std::memcmp(d + 12, "VP8L", 4) == 0 && n >= 25 && d[20] == 0x2f) {
      const uint32_t bits = le32(d + 21);
      h.width = static_cast<int>((bits & 0x3fff) + 1);
      h.height = static_cast<int>(((bits >> 14) & 0x3fff) + 1);
    } else if (std::memcmp(d + 12, "VP8X", 4) == 0 && n >= 30) {
      auto le24 = [&](size_t at) { return uint32_t{d[at]} | (uint32_t{d[at + 1]} << 8) | (uint32_t{d[at + 2]} << 16); };
      h.width = static_cast<int>(le24(24) + 1);
      h.height = static_cast<int>(le24(27) + 1);
    }
  } else if (n >= 8 && le32(d) == 20000630u) {  // OpenEXR magic 76 2f 31 01
    h.format = "OpenEXR";
    // Attributes: name\0 type\0 int32 size, value; the header ends with an empty name.
    size_t pos = 8;
    while (pos < n && d[pos] != 0) {
      const auto* name_end = static_cast<const uint8_t*>(std::memchr(d + pos, 0, n - pos));
      if (name_end == nullptr) return true;
      const std::string name(reinterpret_cast<const char*>(d + pos), static_cast<size_t>(name_end - (d + pos)));
      pos = static_cast<size_t>(name_end - d) + 1;
      if (pos >= n) return true;
      const auto* type_end = static_cast<const uint8_t*>(std::memchr(d + pos, 0, n - pos));
      if (type_end == nullptr) return true;
      const std::string type(reinterpret_cast<const char*>(d + pos), static_cast<size_t>(type_end - (d + pos)));
      pos = static_cast<size_t>(type_end - d) + 1;
      if (n - pos < 4) return true;
      const uint32_t len = le32(d + pos);
      pos += 4;
      if (len > n - pos) return true;
      if (name == "dataWindow" && type == "box2i" && len == 16) {
        const auto c = [&](size_t k) { return int64_t{static_cast<int32_t>(le32(d + pos + 4 * k))}; };
        h.width = sideOf(static_cast<uint64_t>(std::max<int64_t>(c(2) - c(0) + 1, 0)));
        h.height = sideOf(static_cast<uint64_t>(std::max<int64_t>(c(3) - c(1) + 1, 0)));
        return true;
      }
      pos += len;
    }
  } else if (n >= 4 && be32(d) == 0x59a66a95u) {
    h.format = "Sun raster";
    if (n >= 12) {
      h.width = sideOf(be32(d + 4));
      h.height = sideOf(be32(d + 8));
    }
  } else {
    return false;
  }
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
  } else if (ImageHeader ih; readImageHeader(data, size, ih)) {
    // As for a PNG: a 30-byte JPEG may claim 30000x30000 pixels, which OpenCV would allocate
    // (its own cap is 2^30 pixels). Swapped sides pass here: an EXIF orientation may turn them.
    if (ih.width <= 0 || ih.height <= 0) {
      return fmt::format("cannot be decoded: the {} header gives no valid size ({}x{})", ih.format, ih.width,
                         ih.height);
    }
    if (expect.width > 0 && !(ih.width == expect.width && ih.height == expect.height) &&
        !(ih.width == expect.height && ih.height == expect.width)) {
      return fmt::format("is {}x{} ({} header) but {} says {}x{}", ih.width, ih.height, ih.format, expect.source,
                         expect.width, expect.height);
    }
    if (ih.width > kMaxImageSide || ih.height > kMaxImageSide ||
        static_cast<int64_t>(ih.width) * ih.height > kMaxImagePixels) {
      return fmt::format("is {}x{} ({} header): beyond the limits of {} px a side and {} pixels", ih.width,
                         ih.height, ih.format, kMaxImageSide, kMaxImagePixels);
    }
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
