#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "io_test_util.h"
#include "msvio/io/tum_rgbd_reader.h"

namespace msvio {
namespace {

namespace fs = std::filesystem;
using testing_io::contains;
using testing_io::TempDir;
using testing_io::writeFile;

const char* kRgbStamps[] = {"1305031102.175304", "1305031102.211214", "1305031102.243211",
                            "1305031102.275326"};
const char* kDepthStamps[] = {"1305031102.160407", "1305031102.194330", "1305031102.226738",
                              "1305031102.262886"};
constexpr Timestamp kRgb0 = 1305031102175304000;

/// A 4-frame TUM RGB-D folder with the benchmark's own header comments.
struct TumFixture {
  TempDir dir;
  TumFixture() {
    const fs::path root = dir.path();
    fs::create_directories(root / "rgb");
    fs::create_directories(root / "depth");
    std::string rgb = "# color images\n# file: 'rgbd_dataset_freiburg1_xyz.bag'\n# timestamp filename\n";
    std::string depth = "# depth maps\n# file: 'rgbd_dataset_freiburg1_xyz.bag'\n# timestamp filename\n";
    for (int i = 0; i < 4; ++i) {
      // Colour (B, G, R) = (10i, 100, 200): grey = 0.299 R + 0.587 G + 0.114 B.
      cv::Mat bgr(48, 64, CV_8UC3, cv::Scalar(10 * i, 100, 200));
      cv::imwrite((root / "rgb" / (std::string(kRgbStamps[i]) + ".png")).string(), bgr);
      rgb += std::string(kRgbStamps[i]) + " rgb/" + kRgbStamps[i] + ".png\n";
      cv::Mat raw(48, 64, CV_16UC1, cv::Scalar(5000 + 1000 * i));  // 1.0 m + 0.2 m * i at 1/5000
      cv::imwrite((root / "depth" / (std::string(kDepthStamps[i]) + ".png")).string(), raw);
      depth += std::string(kDepthStamps[i]) + " depth/" + kDepthStamps[i] + ".png\n";
    }
    writeFile(root / "rgb.txt", rgb);
    writeFile(root / "depth.txt", depth);
    writeFile(root / "accelerometer.txt",
              "# accelerometer data\n# timestamp ax ay az\n1305031102.160407 -0.0500 -9.7000 0.8000\n"
              "1305031102.170407 -0.0600 -9.7100 0.8100\n");
    writeFile(root / "groundtruth.txt",
              "# timestamp tx ty tz qx qy qz qw\n1305031098.6659 1.3563 0.6305 1.6380 0.6132 "
              "0.5962 -0.3311 -0.3986\n");
  }
};

TEST(TumRgbdReader, MergedStreamWithGreyAndMetricDepth) {
  TumFixture f;
  auto r = openTumRgbd(f.dir.str());
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->format(), "tum-rgbd");
  ASSERT_EQ(r->cameras().size(), 1u);
  EXPECT_EQ(r->cameras()[0].fx, 525.0);
  EXPECT_EQ(r->cameras()[0].cy, 239.5);
  EXPECT_EQ(r->cameras()[0].width, 64);  // from the first image
  EXPECT_EQ(r->cameras()[0].height, 48);
  EXPECT_FALSE(r->imu().has_value());
  ASSERT_EQ(r->imageTimes(0).size(), 4u);
  EXPECT_EQ(r->imageTimes(0)[0], kRgb0);  // exact: no rounding through double
  EXPECT_EQ(r->depthTimes(0)[3], 1305031102262886000);
  ASSERT_EQ(r->accelerometerSamples().size(), 2u);
  EXPECT_EQ(r->accelerometerSamples()[1].first, 1305031102170407000);
  EXPECT_EQ(r->accelerometerSamples()[1].second.y(), -9.71);
  ASSERT_EQ(r->groundTruth().size(), 1u);
  EXPECT_EQ(r->groundTruth()[0].format, "tum");
  EXPECT_TRUE(r->warnings().empty()) << r->warningSummary();

  LoadedMeasurement m;
  std::vector<Timestamp> order;
  int rgb = 0, depth = 0;
  while (r->nextLoaded(m)) {
    if (const auto* img = std::get_if<ImageFrame>(&m)) {
      ASSERT_EQ(img->image.type(), CV_8UC1);
      EXPECT_EQ(img->cam_id, 0);
      const double grey = 0.299 * 200 + 0.587 * 100 + 0.114 * 10 * rgb;
      EXPECT_NEAR(img->image.at<uint8_t>(10, 10), grey, 1.0);
      order.push_back(img->t_ns);
      ++rgb;
    } else if (const auto* d = std::get_if<DepthFrame>(&m)) {
      ASSERT_EQ(d->depth.type(), CV_32FC1);
      EXPECT_EQ(d->cam_id, 0);
      EXPECT_FLOAT_EQ(d->depth.at<float>(3, 3), static_cast<float>((5000 + 1000 * depth) / 5000.0));
      order.push_back(d->t_ns);
      ++depth;
    }
  }
  EXPECT_EQ(rgb, 4);
  EXPECT_EQ(depth, 4);
  ASSERT_EQ(order.size(), 8u);
  for (size_t i = 1; i < order.size(); ++i) EXPECT_LT(order[i - 1], order[i]);
  EXPECT_EQ(order[0], 1305031102160407000);  // depth first, then they alternate
  EXPECT_EQ(order[1], kRgb0);
}

TEST(TumRgbdReader, DepthScaleAndColourAreOptions) {
  TumFixture f;
  DatasetOptions opts;
  opts.tum_depth_scale = 0.001;
  opts.grayscale = false;
  opts.tum_intrinsics = Eigen::Vector4d(517.3, 516.5, 318.6, 255.3);
  auto r = openTumRgbd(f.dir.str(), opts);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->cameras()[0].fx, 517.3);
  auto d = r->loadDepth(DepthFrameRef{0, 0, 1});
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_FLOAT_EQ(d->depth.at<float>(0, 0), 6.0f);  // 6000 units * 1 mm
  auto img = r->loadImage(CameraFrameRef{0, 0, 0});
  ASSERT_TRUE(img.ok());
  EXPECT_EQ(img->image.type(), CV_8UC3);
}

TEST(TumRgbdReader, Eth3dCalibrationTxt) {
  TumFixture f;
  writeFile(f.dir.path() / "calibration.txt", "726.28 726.28 354.65 186.46\n");
  auto r = openTumRgbd(f.dir.str());
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->cameras()[0].fx, 726.28);
  EXPECT_EQ(r->cameras()[0].cy, 186.46);
  writeFile(f.dir.path() / "calibration.txt", "726.28 x 354.65 186.46\n");
  auto bad = openTumRgbd(f.dir.str());
  ASSERT_FALSE(bad.ok());
  EXPECT_TRUE(contains(bad.status().message(), "calibration.txt:1: expected 'fx fy cx cy'"))
      << bad.status().message();
}

TEST(TumRgbdReader, BadLinesAreWarnings) {
  TumFixture f;
  std::string rgb = testing_io::readFile(f.dir.path() / "rgb.txt");
  rgb += "1305031102.311\n";                               // line 8: one column
  rgb += "1305031102.3x rgb/a.png\n";                      // line 9: bad stamp
  rgb += "1305031102.275326 rgb/1305031102.275326.png\n";  // line 10: duplicate
  rgb += "1305031102.400000 rgb/missing.png\n";            // line 11: no file
  writeFile(f.dir.path() / "rgb.txt", rgb);
  writeFile(f.dir.path() / "accelerometer.txt", "1305031102.1 1 2\n1305031102.2 1 2 nan\n");
  auto r = openTumRgbd(f.dir.str());
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->imageTimes(0).size(), 4u);
  EXPECT_EQ(r->warningCount(WarningKind::kMalformedRow), 3u)
      << r->warningSummary();  // 2 rgb + 1 accelerometer
  EXPECT_EQ(r->warningCount(WarningKind::kDuplicate), 1u);
  EXPECT_EQ(r->warningCount(WarningKind::kMissingImage), 1u);
  EXPECT_EQ(r->warningCount(WarningKind::kNonFinite), 1u);
  EXPECT_TRUE(r->accelerometerSamples().empty());
  bool saw_line_11 = false;
  for (const auto& w : r->warnings()) {
    if (w.kind == WarningKind::kMissingImage)
      saw_line_11 = w.line == 11 && contains(w.message, "rgb/missing.png");
  }
  EXPECT_TRUE(saw_line_11);
}

TEST(TumRgbdReader, MissingListIsAnErrorAndOpenDatasetDetects) {
  TempDir empty;
  auto r = openTumRgbd(empty.str());
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(contains(r.status().message(), "rgb.txt: missing TUM RGB-D image list"))
      << r.status().message();
  auto any = openDataset(empty.str());
  ASSERT_FALSE(any.ok());
  EXPECT_TRUE(contains(any.status().message(), "neither an EuRoC/ASL folder")) << any.status().message();

  TumFixture f;
  auto tum = openDataset(f.dir.str());
  ASSERT_TRUE(tum.ok()) << tum.status().message();
  EXPECT_EQ(tum->format(), "tum-rgbd");
  auto euroc = openDataset(testing_io::eurocStatic());
  ASSERT_TRUE(euroc.ok()) << euroc.status().message();
  EXPECT_EQ(euroc->format(), "euroc");
}

}  // namespace
}  // namespace msvio
