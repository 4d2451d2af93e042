// Hostile image files behind a valid data.csv: loadImage must turn every one into a bad-image
// warning with a reason (never a throw, abort, hang or huge allocation), docs/formats.md.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdint>
#include <opencv2/imgcodecs.hpp>
#include <string>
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

TEST(BadImages, OpenCvExceptionsBecomeWarnings) {
  // A BMP header claiming 10^6 x 10^6 8-bit pixels: OpenCV's size check throws cv::Exception.
  std::string bmp = "BM";
  auto le32 = [&](uint32_t v) {
    for (int k = 0; k < 4; ++k) bmp.push_back(static_cast<char>((v >> (8 * k)) & 0xff));
  };
  le32(1078);
  le32(0);
  le32(1078);
  le32(40);
  le32(1'000'000);
  le32(1'000'000);
  bmp += std::string("\x01\x00\x08\x00", 4);
  for (int k = 0; k < 6; ++k) le32(0);
  bmp += std::string(1024, '\0');  // palette
  Cam0 f;
  writeFile(f.png(1), bmp);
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
