// The 8-bit grey PNG fast path must return exactly what cv::imread / cv::imdecode return, for
// every PNG filter type, zlib level and strategy, and hand everything else back to OpenCV.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "../../src/io/image_file.h"
#include "../../src/io/png_gray8.h"
#include "io_test_util.h"
#include "msvio/io/euroc_reader.h"

namespace msvio {
namespace {

using io_detail::ImageLoader;
using io_detail::PngGray8Reader;

/// Grey test images with different local structure, so that libpng's adaptive filter choice
/// uses every filter type: noise (Paeth/Average), constant (None), row copies (Up), ramps (Sub),
/// smooth shading with noise (like rendered and real camera images).
std::vector<cv::Mat> testImages() {
  std::vector<cv::Mat> out;
  std::mt19937 rng(7);
  for (cv::Size sz : {cv::Size(752, 480), cv::Size(1, 1), cv::Size(3, 7), cv::Size(64, 33), cv::Size(511, 2)}) {
    cv::Mat noise(sz, CV_8UC1);
    cv::randu(noise, 0, 256);
    out.push_back(noise);
    out.push_back(cv::Mat(sz, CV_8UC1, cv::Scalar(rng() % 256)));
    cv::Mat rows(sz, CV_8UC1);
    for (int y = 0; y < sz.height; ++y) {
      for (int x = 0; x < sz.width; ++x) rows.at<uint8_t>(y, x) = static_cast<uint8_t>((x * 37) % 251);
    }
    out.push_back(rows);
    cv::Mat ramp(sz, CV_8UC1);
    for (int y = 0; y < sz.height; ++y) {
      for (int x = 0; x < sz.width; ++x) ramp.at<uint8_t>(y, x) = static_cast<uint8_t>(x + 3 * y);
    }
    out.push_back(ramp);
    cv::Mat shade(sz, CV_8UC1), n(sz, CV_8UC1);
    for (int y = 0; y < sz.height; ++y) {
      for (int x = 0; x < sz.width; ++x) {
        shade.at<uint8_t>(y, x) = static_cast<uint8_t>(128 + 100 * std::sin(0.05 * x) * std::cos(0.07 * y));
      }
    }
    cv::randn(n, 0, 3);
    out.push_back(shade + n);
  }
  return out;
}

TEST(PngGray8, IdenticalToOpenCvForEveryFilterLevelAndStrategy) {
  PngGray8Reader reader;
  int decoded = 0;
  for (const cv::Mat& img : testImages()) {
    for (int level : {0, 1, 6, 9}) {
      for (int strategy : {cv::IMWRITE_PNG_STRATEGY_DEFAULT, cv::IMWRITE_PNG_STRATEGY_FILTERED,
                           cv::IMWRITE_PNG_STRATEGY_HUFFMAN_ONLY, cv::IMWRITE_PNG_STRATEGY_RLE,
                           cv::IMWRITE_PNG_STRATEGY_FIXED}) {
        std::vector<uint8_t> png;
        ASSERT_TRUE(cv::imencode(".png", img, png, {cv::IMWRITE_PNG_COMPRESSION, level, cv::IMWRITE_PNG_STRATEGY, strategy}));
        const cv::Mat ref = cv::imdecode(png, cv::IMREAD_GRAYSCALE);
        ASSERT_EQ(cv::norm(ref, img, cv::NORM_INF), 0.0);
        cv::Mat got;
        ASSERT_EQ(reader.decode(png.data(), png.size(), got), PngGray8Reader::Outcome::kDecoded)
            << img.cols << "x" << img.rows << " level " << level << " strategy " << strategy;
        ASSERT_EQ(got.type(), CV_8UC1);
        ASSERT_EQ(got.size(), ref.size());
        EXPECT_EQ(cv::norm(got, ref, cv::NORM_INF), 0.0)
            << img.cols << "x" << img.rows << " level " << level << " strategy " << strategy;
        ++decoded;
      }
    }
  }
  EXPECT_EQ(decoded, 25 * 4 * 5);
  // Each of the five filter types was exercised (else the equality above proves less).
  for (int f = 0; f < 5; ++f) EXPECT_GT(reader.filterCounts()[f], 10u) << "filter " << f;
  std::printf("rows per filter type: %llu %llu %llu %llu %llu\n",
              static_cast<unsigned long long>(reader.filterCounts()[0]),
              static_cast<unsigned long long>(reader.filterCounts()[1]),
              static_cast<unsigned long long>(reader.filterCounts()[2]),
              static_cast<unsigned long long>(reader.filterCounts()[3]),
              static_cast<unsigned long long>(reader.filterCounts()[4]));
}

TEST(PngGray8, RealEurocImageIdenticalToImread) {
  const std::string dir = "../shared/data/euroc_v101_static/mav0/cam0/data";
  int n = 0;
  PngGray8Reader reader;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (n >= 5) break;
    const cv::Mat ref = cv::imread(e.path().string(), cv::IMREAD_GRAYSCALE);
    cv::Mat got;
    ASSERT_EQ(reader.read(e.path().string(), got), PngGray8Reader::Outcome::kDecoded) << e.path();
    EXPECT_EQ(cv::norm(got, ref, cv::NORM_INF), 0.0) << e.path();
    ++n;
  }
  EXPECT_EQ(n, 5);
}

TEST(PngGray8, OtherFormatsAndDamageGoBackToOpenCv) {
  PngGray8Reader reader;
  cv::Mat grey(20, 30, CV_8UC1), colour(20, 30, CV_8UC3), deep(20, 30, CV_16UC1), out;
  cv::randu(grey, 0, 256);
  cv::randu(colour, 0, 256);
  cv::randu(deep, 0, 65535);
  std::vector<uint8_t> png;
  ASSERT_TRUE(cv::imencode(".png", colour, png));
  EXPECT_EQ(reader.decode(png.data(), png.size(), out), PngGray8Reader::Outcome::kUnsupported);
  ASSERT_TRUE(cv::imencode(".png", deep, png));
  EXPECT_EQ(reader.decode(png.data(), png.size(), out), PngGray8Reader::Outcome::kUnsupported);
  ASSERT_TRUE(cv::imencode(".jpg", grey, png));
  EXPECT_EQ(reader.decode(png.data(), png.size(), out), PngGray8Reader::Outcome::kUnsupported);
  ASSERT_TRUE(cv::imencode(".png", grey, png));
  ASSERT_EQ(reader.decode(png.data(), png.size(), out), PngGray8Reader::Outcome::kDecoded);
  // Truncated anywhere, or with a corrupted compressed byte: never decoded as if intact.
  for (size_t cut : {size_t{8}, size_t{40}, png.size() / 2, png.size() - 13, png.size() - 1}) {
    EXPECT_EQ(reader.decode(png.data(), cut, out), PngGray8Reader::Outcome::kUnsupported) << cut;
  }
  std::vector<uint8_t> bad = png;
  bad[bad.size() / 2] ^= 0x5a;
  EXPECT_EQ(reader.decode(bad.data(), bad.size(), out), PngGray8Reader::Outcome::kUnsupported);
  EXPECT_EQ(reader.read("/nonexistent/file.png", out), PngGray8Reader::Outcome::kUnsupported);
}

TEST(PngGray8, NeverWritesIntoASharedImage) {
  PngGray8Reader reader;
  cv::Mat a(10, 12, CV_8UC1, cv::Scalar(1)), b(10, 12, CV_8UC1, cv::Scalar(2));
  std::vector<uint8_t> pa, pb;
  ASSERT_TRUE(cv::imencode(".png", a, pa));
  ASSERT_TRUE(cv::imencode(".png", b, pb));
  cv::Mat out;
  ASSERT_EQ(reader.decode(pa.data(), pa.size(), out), PngGray8Reader::Outcome::kDecoded);
  const cv::Mat held = out;  // e.g. an ImageFrame still in a queue
  ASSERT_EQ(reader.decode(pb.data(), pb.size(), out), PngGray8Reader::Outcome::kDecoded);
  EXPECT_EQ(held.at<uint8_t>(3, 4), 1);
  EXPECT_EQ(out.at<uint8_t>(3, 4), 2);
  // Not shared: the buffer is reused.
  const uint8_t* before = out.data;
  ASSERT_EQ(reader.decode(pa.data(), pa.size(), out), PngGray8Reader::Outcome::kDecoded);
  EXPECT_EQ(out.data, before);
  EXPECT_EQ(out.at<uint8_t>(3, 4), 1);
}

TEST(PngGray8, WrongChunkCrcGoesBackToOpenCv) {
  PngGray8Reader reader;
  cv::Mat grey(20, 30, CV_8UC1), out;
  cv::randu(grey, 0, 256);
  std::vector<uint8_t> png;
  ASSERT_TRUE(cv::imencode(".png", grey, png));
  ASSERT_EQ(reader.decode(png.data(), png.size(), out), PngGray8Reader::Outcome::kDecoded);
  // Last byte of the IDAT CRC (IEND is the last 12 bytes) and of the IHDR CRC (bytes 29-32).
  for (size_t at : {png.size() - 13, size_t{32}}) {
    std::vector<uint8_t> bad = png;
    bad[at] ^= 0x01;
    EXPECT_EQ(reader.decode(bad.data(), bad.size(), out), PngGray8Reader::Outcome::kUnsupported) << at;
  }
}

TEST(PngGray8, HeaderClaimingMoreThanTheDataCanHoldIsRefusedBeforeAllocating) {
  PngGray8Reader reader;
  cv::Mat out;
  // 8192 x 8192 is within the pixel cap, but 20-odd bytes of deflate data cannot expand to
  // 64 MB: refused without the 64 MB inflate buffer.
  const std::string png = testing_io::pngClaiming(8192, 8192);
  ASSERT_LT(png.size(), 100u);
  EXPECT_EQ(reader.decode(reinterpret_cast<const uint8_t*>(png.data()), png.size(), out),
            PngGray8Reader::Outcome::kUnsupported);
  EXPECT_LT(reader.bufferBytes(), size_t{1} << 20);
  const std::string beyond = testing_io::pngClaiming(32768, 32768);  // over the side cap
  EXPECT_EQ(reader.decode(reinterpret_cast<const uint8_t*>(beyond.data()), beyond.size(), out),
            PngGray8Reader::Outcome::kUnsupported);
  EXPECT_LT(reader.bufferBytes(), size_t{1} << 20);
}

TEST(ImageLoader, HardCapsWithoutASensorYamlAndNoResidentHugeBuffer) {
  testing_io::TempDir dir;
  ImageLoader loader;
  cv::Mat out;
  const std::string bomb = dir.str("bomb.png");
  testing_io::writeFile(bomb, testing_io::pngClaiming(32768, 32768));
  std::string why = loader.load(bomb, {}, cv::IMREAD_GRAYSCALE, out);
  EXPECT_NE(why.find("is 32768x32768 (PNG header): beyond the limits"), std::string::npos) << why;
  EXPECT_LT(loader.bufferBytes(), size_t{1} << 20);
  // A valid large image loads (no size known), then a small one: the large buffers go.
  cv::Mat big(2400, 2400, CV_8UC1), small(12, 16, CV_8UC1, cv::Scalar(7));
  cv::randu(big, 0, 256);
  const std::string big_png = dir.str("big.png"), small_png = dir.str("small.png");
  ASSERT_TRUE(cv::imwrite(big_png, big, {cv::IMWRITE_PNG_COMPRESSION, 0}));
  ASSERT_TRUE(cv::imwrite(small_png, small));
  ASSERT_EQ(loader.load(big_png, {}, cv::IMREAD_GRAYSCALE, out), "");
  EXPECT_EQ(cv::norm(out, big, cv::NORM_INF), 0.0);
  EXPECT_GT(loader.bufferBytes(), size_t{2400} * 2400);
  cv::Mat small_out;
  ASSERT_EQ(loader.load(small_png, {}, cv::IMREAD_GRAYSCALE, small_out), "");
  EXPECT_EQ(small_out.at<uint8_t>(3, 4), 7);
  EXPECT_LT(loader.bufferBytes(), size_t{1} << 20);
  // With a size known, a file far larger than that size can take is not read at all.
  why = loader.load(big_png, {16, 12, "cam0"}, cv::IMREAD_GRAYSCALE, out);
  EXPECT_NE(why.find("bytes, more than the"), std::string::npos) << why;
  EXPECT_LT(loader.bufferBytes(), size_t{1} << 20);
}

}  // namespace
}  // namespace msvio
