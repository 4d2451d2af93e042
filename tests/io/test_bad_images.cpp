// Hostile image files behind a valid data.csv: loadImage must turn every one into a bad-image
// warning with a reason (never a throw, abort, hang or huge allocation), docs/formats.md.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdint>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "../../src/io/image_file.h"
#include "io_test_util.h"
#include "msvio/io/euroc_reader.h"
#include "msvio/io/sensor_yaml.h"

namespace msvio {
namespace {

namespace fs = std::filesystem;
using testing_io::contains;
using testing_io::pngClaiming;
using testing_io::TempDir;
using testing_io::writeFile;

constexpr Timestamp kT0 = 1'000'000'000'000;
constexpr Timestamp kCamDt = 50'000'000;

/// mav0 with cam0 (16x12, `n` frames), no IMU.
struct Cam0 {
  TempDir dir;
  fs::path data;
  explicit Cam0(int n = 3) : data(dir.path() / "mav0" / "cam0" / "data") {
    fs::create_directories(data);
    CameraCalibration cam;
    cam.width = 16;
    cam.height = 12;
    EXPECT_TRUE(writeCameraSensorYaml((data.parent_path() / "sensor.yaml").string(), cam).ok());
    std::string csv = "#timestamp [ns],filename\n";
    for (int i = 0; i < n; ++i) {
      cv::imwrite(png(i), cv::Mat(12, 16, CV_8UC1, cv::Scalar(10 * i)));
      csv += std::to_string(kT0 + i * kCamDt) + "," + std::to_string(kT0 + i * kCamDt) + ".png\n";
    }
    writeFile(data.parent_path() / "data.csv", csv);
  }
  std::string png(int i) const { return (data / (std::to_string(kT0 + i * kCamDt) + ".png")).string(); }
  Result<DatasetReader> open(bool check_files = true) const {
    DatasetOptions o;
    o.require_imu = false;
    o.check_image_files = check_files;
    o.max_logged_warnings = 0;
    return openEuroc(dir.str(), o);
  }
};

/// loadImage of frame `i`: its error message ("" when it loaded).
std::string loadError(DatasetReader& r, int i) {
  auto img = r.loadImage(CameraFrameRef{kT0 + i * kCamDt, 0, static_cast<uint32_t>(i)});
  return img.ok() ? "" : img.status().message();
}

TEST(BadImages, HugeHeaderIsCheckedAgainstSensorYamlBeforeDecoding) {
  Cam0 f;
  writeFile(f.png(1), pngClaiming(1'000'000, 1'000'000));  // cv::imread throws on this one
  auto r = f.open();
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(loadError(*r, 0), "");
  const std::string e = loadError(*r, 1);
  EXPECT_TRUE(contains(e, "data.csv:3: image " + f.png(1) + " is 1000000x1000000 but cam0 says 16x12")) << e;
  EXPECT_EQ(loadError(*r, 2), "");
  ASSERT_EQ(r->warningCount(WarningKind::kBadImage), 1u);
}

/// Little- and big-endian integers appended to a byte string (hand-made image headers).
void le(std::string& s, uint64_t v, int bytes) {
  for (int k = 0; k < bytes; ++k) s.push_back(static_cast<char>((v >> (8 * k)) & 0xff));
}
void be(std::string& s, uint64_t v, int bytes) {
  for (int k = bytes - 1; k >= 0; --k) s.push_back(static_cast<char>((v >> (8 * k)) & 0xff));
}

/// A BMP header claiming w x h 8-bit pixels, with a palette and no pixel data.
std::string bmpClaiming(uint32_t w, uint32_t h) {
  std::string bmp = "BM";
  for (uint32_t v : {1078u, 0u, 1078u, 40u, w, h}) le(bmp, v, 4);
  bmp += std::string("\x01\x00\x08\x00", 4);
  for (int k = 0; k < 6; ++k) le(bmp, 0, 4);
  return bmp + std::string(1024, '\0');  // palette
}

/// Tiny files of each non-PNG format readImageHeader reads, each claiming w x h (w, h < 65536).
std::vector<std::pair<std::string, std::string>> headersClaiming(uint32_t w, uint32_t h) {
  std::vector<std::pair<std::string, std::string>> files;
  // JPEG: SOI, an APP0 (JFIF) segment, a fill byte, then SOF0 (8-bit, 1 component).
  std::string jpg = "\xFF\xD8\xFF\xE0";
  be(jpg, 16, 2);
  jpg += std::string("JFIF\0\x01\x01\0\0\x01\0\x01\0\0", 14);
  jpg += "\xFF\xFF\xC0";
  be(jpg, 11, 2);
  jpg.push_back(8);
  be(jpg, h, 2);
  be(jpg, w, 2);
  jpg += std::string("\x01\x01\x11\x00", 4);
  files.emplace_back("JPEG", jpg);
  // TIFF (big-endian): one IFD with ImageWidth (SHORT) and ImageLength (LONG).
  std::string tif = "MM";
  be(tif, 42, 2);
  be(tif, 8, 4);
  be(tif, 2, 2);
  for (auto [tag, type, v] : {std::tuple<uint32_t, uint32_t, uint32_t>{256, 3, w << 16}, {257, 4, h}}) {
    be(tif, tag, 2);
    be(tif, type, 2);
    be(tif, 1, 4);
    be(tif, v, 4);
  }
  be(tif, 0, 4);
  files.emplace_back("TIFF", tif);
  files.emplace_back("BMP", bmpClaiming(w, h));
  files.emplace_back("PNM", "P5\n# a comment\n" + std::to_string(w) + " " + std::to_string(h) + "\n255\n" +
                                std::string(64, '\0'));
  // WebP lossless: RIFF, WEBP, a VP8L chunk whose 14-bit fields hold w-1 and h-1.
  std::string webp = "RIFF";
  le(webp, 30, 4);
  webp += "WEBPVP8L";
  le(webp, 10, 4);
  webp.push_back(0x2f);
  le(webp, ((std::min<uint32_t>(h, 16384) - 1) << 14) | (std::min<uint32_t>(w, 16384) - 1), 4);
  webp += std::string(6, '\0');
  files.emplace_back("WebP", webp);
  // OpenEXR: magic, version 2, a channels attribute, then dataWindow (box2i, inclusive).
  std::string exr;
  le(exr, 20000630, 4);
  le(exr, 2, 4);
  exr += std::string("channels\0chlist\0", 16);
  le(exr, 1, 4);
  exr.push_back('\0');
  exr += std::string("dataWindow\0box2i\0", 17);
  le(exr, 16, 4);
  for (uint32_t v : {0u, 0u, w - 1, h - 1}) le(exr, v, 4);
  exr.push_back('\0');
  files.emplace_back("OpenEXR", exr);
  std::string ras;
  for (uint32_t v : {0x59a66a95u, w, h, 8u, w * 1u, 1u, 0u, 0u}) be(ras, v, 4);
  files.emplace_back("Sun raster", ras);
  return files;
}

// The size in a non-PNG header is checked against sensor.yaml (or, with no size to expect,
// the hard caps) before OpenCV decodes and allocates it: a 34-byte JPEG may claim 60000x50000
// pixels (3 GB), a 31-byte WebP 16384x16384.
TEST(BadImages, NonPngHeadersAreCheckedBeforeDecoding) {
  Cam0 f;
  for (const auto& [format, bytes] : headersClaiming(60000, 50000)) {
    SCOPED_TRACE(format);
    writeFile(f.png(1), bytes);
    io_detail::ImageHeader h;
    ASSERT_TRUE(io_detail::readImageHeader(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), h));
    EXPECT_EQ(std::string(h.format), format);
    const bool webp = format == "WebP";
    const std::string claim = webp ? "16384x16384" : "60000x50000";
    EXPECT_EQ(std::to_string(h.width) + "x" + std::to_string(h.height), claim);
    for (int flags : {cv::IMREAD_GRAYSCALE, cv::IMREAD_UNCHANGED}) {
      io_detail::ImageLoader loader;
      cv::Mat out;
      EXPECT_EQ(loader.load(f.png(1), {16, 12, "cam0"}, flags, out),
                "is " + claim + " (" + format + " header) but cam0 says 16x12");
      EXPECT_EQ(loader.load(f.png(1), {}, flags, out),
                "is " + claim + " (" + format + " header): beyond the limits of 16384 px a side and 67108864 pixels");
    }
    // Every byte short of the size fields: no size, no read past the end (ASan).
    const size_t cut = format == "PNM" ? 16 : format == "JPEG" ? 25 : webp ? 24 : 11;
    ASSERT_TRUE(io_detail::readImageHeader(reinterpret_cast<const uint8_t*>(bytes.data()), cut, h));
    EXPECT_TRUE(h.width <= 0 || h.height <= 0) << h.width << "x" << h.height;
  }
  auto r = f.open();
  ASSERT_TRUE(r.ok());
  const std::string e = loadError(*r, 1);  // the last one written: Sun raster
  EXPECT_TRUE(contains(e, "data.csv:3: image " + f.png(1) + " is 60000x50000 (Sun raster header) but cam0 says 16x12"))
      << e;
  EXPECT_EQ(loadError(*r, 2), "");
}

// What OpenCV writes at cam0's size passes the header check and decodes; width and height
// swapped (an EXIF orientation turns them) pass the header and fail after decoding.
TEST(BadImages, RealNonPngFilesPassTheHeaderCheck) {
  Cam0 f;
  const cv::Mat img(12, 16, CV_8UC1, cv::Scalar(77));
  int tested = 0;
  for (const char* e : {".jpg", ".tiff", ".bmp", ".pgm", ".webp", ".ras"}) {
    const std::string ext = e;
    SCOPED_TRACE(ext);
    std::vector<uint8_t> bytes;
    const cv::Mat src = img;
    if (!cv::haveImageWriter("x" + ext) || !cv::imencode(ext, src, bytes)) continue;
    io_detail::ImageHeader h;
    ASSERT_TRUE(io_detail::readImageHeader(bytes.data(), bytes.size(), h));
    EXPECT_EQ(h.width, 16);
    EXPECT_EQ(h.height, 12);
    writeFile(f.png(1), std::string(bytes.begin(), bytes.end()));
    io_detail::ImageLoader loader;
    cv::Mat out;
    EXPECT_EQ(loader.load(f.png(1), {16, 12, "cam0"}, cv::IMREAD_GRAYSCALE, out), "");
    EXPECT_EQ(out.cols, 16);
    ASSERT_TRUE(cv::imencode(ext, src.t(), bytes));
    writeFile(f.png(2), std::string(bytes.begin(), bytes.end()));
    EXPECT_EQ(loader.load(f.png(2), {16, 12, "cam0"}, cv::IMREAD_GRAYSCALE, out), "");
    auto r = f.open();
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(loadError(*r, 1), "");
    EXPECT_TRUE(contains(loadError(*r, 2), f.png(2) + " is 12x16 but cam0 says 16x12")) << loadError(*r, 2);
    ++tested;
  }
  EXPECT_EQ(tested, 6);  // every one of these encoders is in Debian's OpenCV
}

// A damaged header (a JPEG that ends before its frame header, a TIFF whose IFD lies past the
// end) is refused with the reason, not passed to a decoder.
TEST(BadImages, NonPngHeaderWithoutASizeIsRefused) {
  Cam0 f;
  io_detail::ImageLoader loader;
  cv::Mat out;
  writeFile(f.png(1), std::string("\xFF\xD8\xFF\xE0\x00\x10JFIF", 10));
  EXPECT_EQ(loader.load(f.png(1), {16, 12, "cam0"}, cv::IMREAD_GRAYSCALE, out),
            "cannot be decoded: the JPEG header gives no valid size (0x0)");
  writeFile(f.png(1), std::string("II*\0\xff\xff\xff\x7f", 8));
  EXPECT_EQ(loader.load(f.png(1), {}, cv::IMREAD_UNCHANGED, out),
            "cannot be decoded: the TIFF header gives no valid size (0x0)");
}

TEST(BadImages, OpenCvExceptionsBecomeWarnings) {
  // A Radiance HDR header (a format msvio reads no header of) claiming 10^6 x 10^6 pixels:
  // OpenCV's size check throws cv::Exception.
  Cam0 f;
  writeFile(f.png(1), "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 1000000 +X 1000000\n" + std::string(64, '\0'));
  auto r = f.open();
  ASSERT_TRUE(r.ok()) << r.status().message();
  const std::string e = loadError(*r, 1);
  EXPECT_TRUE(contains(e, f.png(1) + " cannot be decoded: OpenCV: ")) << e;
  EXPECT_EQ(loadError(*r, 2), "");
}

TEST(BadImages, DirectoryAndFifoAreRefusedWithoutBlocking) {
  Cam0 f;
  fs::remove(f.png(1));
  fs::create_directories(f.png(1));  // ftell() of a directory is ~2^63
  fs::remove(f.png(2));
  ASSERT_EQ(::mkfifo(f.png(2).c_str(), 0600), 0);  // fopen() of a FIFO waits for a writer
  auto r = f.open(/*check_files=*/false);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(contains(loadError(*r, 1), f.png(1) + " is a directory, not an image file"))
      << loadError(*r, 1);
  EXPECT_TRUE(contains(loadError(*r, 2), f.png(2) + " is not a regular file")) << loadError(*r, 2);
  EXPECT_EQ(loadError(*r, 0), "");
  // With the open-time check (the default) both rows are skipped as missing.
  auto checked = f.open(true);
  ASSERT_TRUE(checked.ok());
  EXPECT_EQ(checked->warningCount(WarningKind::kMissingImage), 2u);
}

TEST(BadImages, ChunkCrcIsCheckedAndTheReasonIsLibpngs) {
  Cam0 f;
  std::string png = testing_io::readFile(f.png(1));
  // The IDAT's CRC: the 4 bytes before IEND's 12.
  ASSERT_GT(png.size(), 16u);
  png[png.size() - 13] = static_cast<char>(png[png.size() - 13] ^ 0x01);
  writeFile(f.png(1), png);
  std::string truncated = testing_io::readFile(f.png(2));
  writeFile(f.png(2), truncated.substr(0, truncated.size() - 20));
  auto r = f.open();
  ASSERT_TRUE(r.ok());
  const std::string e1 = loadError(*r, 1), e2 = loadError(*r, 2);
  EXPECT_TRUE(contains(e1, " cannot be decoded: libpng: ") && contains(e1, "CRC")) << e1;
  EXPECT_TRUE(contains(e2, " cannot be decoded: truncated or damaged: chunk 'IDAT' at byte ")) << e2;
  ASSERT_EQ(r->warningCount(WarningKind::kBadImage), 2u);
  EXPECT_TRUE(contains(r->warnings()[0].message, "CRC")) << r->warnings()[0].message;
  EXPECT_TRUE(contains(r->warnings()[0].message, ": frame skipped")) << r->warnings()[0].message;
}

TEST(BadImages, ChunkLengthBeyondTheFileIsRefusedBeforeLibpngAllocatesIt) {
  // fuzz_png's finding: 84 bytes, a 1x1 grey PNG whose tEXt chunk declares 1950701684 bytes;
  // cv::imdecode (libpng's png_read_info) allocated 1.9 GB for it. Here at cam0's size.
  std::string png = pngClaiming(16, 12);
  const std::string tail = png.substr(33);  // IDAT, IEND
  png = png.substr(0, 33) + std::string("\x74\x45\x58\x74tEXtiTXt", 12) + tail;
  Cam0 f;
  writeFile(f.png(1), png);
  auto r = f.open();
  ASSERT_TRUE(r.ok());
  for (int flags : {cv::IMREAD_GRAYSCALE, cv::IMREAD_UNCHANGED}) {
    io_detail::ImageLoader loader;
    cv::Mat out;
    const std::string why = loader.load(f.png(1), {}, flags, out);
    EXPECT_EQ(why, "cannot be decoded: truncated or damaged: chunk 'tEXt' at byte 33 declares 1950701684 bytes, " +
                       std::to_string(png.size() - 33 - 8 - 4) + " remain");
  }
  const std::string e = loadError(*r, 1);
  EXPECT_TRUE(contains(e, "chunk 'tEXt' at byte 33 declares 1950701684 bytes")) << e;
}

TEST(BadImages, EmptyImageNameIsNamedAsSuch) {
  Cam0 f;
  writeFile(f.data.parent_path() / "data.csv",
            testing_io::readFile(f.data.parent_path() / "data.csv") + "1000300000000,\n1000400000000\n");
  auto r = f.open();
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->warningCount(WarningKind::kMalformedRow), 2u);
  EXPECT_TRUE(contains(r->warnings()[0].message, "data.csv:5: the image file name is empty: row skipped"))
      << r->warnings()[0].message;
  EXPECT_TRUE(contains(r->warnings()[1].message,
                       "data.csv:6: expected 2 columns (time stamp, file name), got 1: row skipped"))
      << r->warnings()[1].message;
}

}  // namespace
}  // namespace msvio
