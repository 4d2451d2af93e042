// msvio::Clahe gives exactly cv::CLAHE's pixels (the tracker's output, and so every trajectory,
// stays bit for bit what it was with the library call).

#include <random>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "frontend_test_data.h"
#include "msvio/frontend/clahe.h"

namespace msvio {
namespace {

/// Pixels where the two differ, and the first of them (for the failure message).
int countDifferences(const cv::Mat& a, const cv::Mat& b, std::string& first) {
  int n = 0;
  for (int y = 0; y < a.rows; ++y) {
    for (int x = 0; x < a.cols; ++x) {
      if (a.at<uint8_t>(y, x) == b.at<uint8_t>(y, x)) continue;
      if (n++ == 0) {
        first = "at (" + std::to_string(x) + ", " + std::to_string(y) + "): " + std::to_string(a.at<uint8_t>(y, x)) +
                " vs " + std::to_string(b.at<uint8_t>(y, x));
      }
    }
  }
  return n;
}

void expectSameAsOpenCv(const cv::Mat& img, double clip, int tiles, const std::string& what) {
  cv::Mat ref, mine;
  cv::createCLAHE(clip, cv::Size(tiles, tiles))->apply(img, ref);
  Clahe clahe(clip, tiles);
  clahe.apply(img, mine);
  ASSERT_EQ(mine.size(), img.size()) << what;
  ASSERT_EQ(mine.type(), CV_8UC1) << what;
  std::string first;
  EXPECT_EQ(countDifferences(ref, mine, first), 0) << what << ", first difference " << first;
  // Again with the buffers of the first call (a second image of the same size).
  cv::Mat flipped, ref2;
  cv::flip(img, flipped, 1);
  cv::createCLAHE(clip, cv::Size(tiles, tiles))->apply(flipped, ref2);
  clahe.apply(flipped, mine);
  EXPECT_EQ(countDifferences(ref2, mine, first), 0) << what << " (second call), first difference " << first;
}

TEST(Clahe, SameAsOpenCvOnTheEurocFrames) {
  const auto frames = test::loadEurocStaticCam0();
  ASSERT_GE(frames.size(), 3u);
  for (size_t k = 0; k < 3; ++k) {
    for (const double clip : {3.0, 1.0, 40.0}) {
      for (const int tiles : {8, 4, 16, 1}) {
        expectSameAsOpenCv(frames[k].image, clip, tiles,
                           "frame " + std::to_string(k) + " clip " + std::to_string(clip) + " tiles " +
                               std::to_string(tiles));
      }
    }
  }
}

TEST(Clahe, SameAsOpenCvOnRandomAndFlatImages) {
  std::mt19937 rng(7);
  // (width, height, tiles): multiples of the grid take the fast path; the rest (7, 13 tiles
  // on 752 x 480, odd sizes) go to OpenCV and must of course match as well.
  const int cases[][3] = {{752, 480, 8}, {64, 48, 8}, {96, 96, 3}, {752, 480, 16}, {750, 478, 8}, {101, 67, 7},
                          {752, 480, 13}, {16, 16, 16}};
  int n = 0;
  for (const auto& c : cases) {
    cv::Mat noise(c[1], c[0], CV_8UC1), blocks(c[1], c[0], CV_8UC1), flat(c[1], c[0], CV_8UC1, cv::Scalar(117));
    std::uniform_int_distribution<int> u(0, 255), narrow(100, 110);
    for (int y = 0; y < c[1]; ++y) {
      for (int x = 0; x < c[0]; ++x) {
        noise.at<uint8_t>(y, x) = static_cast<uint8_t>(u(rng));
        // Low-contrast texture with bright squares: heavy clipping in some tiles, none in others.
        blocks.at<uint8_t>(y, x) = static_cast<uint8_t>(((x / 9 + y / 5) % 4 == 0) ? 250 : narrow(rng));
      }
    }
    for (const double clip : {3.0, 0.5, 0.0}) {
      const std::string what = std::to_string(c[0]) + "x" + std::to_string(c[1]) + " tiles " + std::to_string(c[2]) +
                               " clip " + std::to_string(clip);
      expectSameAsOpenCv(noise, clip, c[2], "noise " + what);
      expectSameAsOpenCv(blocks, clip, c[2], "blocks " + what);
      expectSameAsOpenCv(flat, clip, c[2], "flat " + what);
      n += 3;
    }
  }
  EXPECT_EQ(n, 72);
}

TEST(Clahe, ReallocatesOnlyWhenTheSizeChanges) {
  const auto frames = test::loadEurocStaticCam0();
  ASSERT_GE(frames.size(), 2u);
  Clahe clahe(3.0, 8);
  cv::Mat out;
  clahe.apply(frames[0].image, out);
  const uint8_t* data = out.data;
  clahe.apply(frames[1].image, out);
  EXPECT_EQ(out.data, data);
  cv::Mat small;
  cv::resize(frames[1].image, small, cv::Size(376, 240), 0, 0, cv::INTER_AREA);
  clahe.apply(small, out);
  EXPECT_EQ(out.size(), small.size());
  cv::Mat ref;
  cv::createCLAHE(3.0, cv::Size(8, 8))->apply(small, ref);
  std::string first;
  EXPECT_EQ(countDifferences(ref, out, first), 0) << first;
}

}  // namespace
}  // namespace msvio
