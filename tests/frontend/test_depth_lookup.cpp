// Feature depths from a registered depth image (frontend/depth_lookup.h, thesis 7.3): bilinear
// on a smooth surface, none at a discontinuity, a hole, out of range or NaN; a depth image of the
// wrong size or type is an error, never a crash.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <opencv2/core.hpp>

#include "msvio/frontend/depth_lookup.h"

namespace msvio {
namespace {

FeatureFrame frameAt(std::initializer_list<Eigen::Vector2d> px) {
  FeatureFrame f;
  int64_t id = 0;
  for (const auto& p : px) {
    FeatureObservation o;
    o.id = id++;
    o.px = p;
    f.features.push_back(o);
  }
  return f;
}

TEST(DepthLookup, BilinearOnASlantedPlaneIsExact) {
  // z = 1 + 0.01 u + 0.005 v: bilinear interpolation of a plane is exact.
  cv::Mat d(48, 64, CV_32FC1);
  for (int v = 0; v < d.rows; ++v)
    for (int u = 0; u < d.cols; ++u) d.at<float>(v, u) = static_cast<float>(1.0 + 0.01 * u + 0.005 * v);
  FeatureFrame f = frameAt({{10.3, 20.7}, {0.0, 0.0}, {62.5, 46.5}});
  DepthLookupStats st;
  ASSERT_TRUE(attachDepth(d, 64, 48, 0.1, 10.0, DepthLookupOptions{}, f, &st).ok());
  EXPECT_NEAR(f.features[0].depth_m, 1.0 + 0.01 * 10.3 + 0.005 * 20.7, 1e-6);
  EXPECT_NEAR(f.features[1].depth_m, 1.0, 1e-6);
  EXPECT_NEAR(f.features[2].depth_m, 1.0 + 0.01 * 62.5 + 0.005 * 46.5, 1e-6);
  EXPECT_EQ(st.with_depth, 3);
}

TEST(DepthLookup, NoDepthAtEdgesHolesOutOfRangeAndNaN) {
  cv::Mat d(48, 64, CV_32FC1, cv::Scalar(2.0f));
  d(cv::Rect(32, 0, 32, 48)).setTo(4.0f);                         // a step at u = 32
  d.at<float>(10, 10) = 0.0f;                                     // a hole
  d.at<float>(20, 10) = std::numeric_limits<float>::quiet_NaN();  // NaN
  d.at<float>(30, 10) = 20.0f;                                    // beyond max range
  d.at<float>(40, 10) = std::numeric_limits<float>::infinity();
  FeatureFrame f = frameAt({{31.5, 5.0},
                            {10.2, 10.4},
                            {9.6, 19.5},
                            {10.0, 30.0},
                            {10.5, 40.5},
                            {-0.5, 3.0},
                            {63.5, 3.0},
                            {std::nan(""), 3.0},
                            {5.0, 5.0}});
  DepthLookupStats st;
  ASSERT_TRUE(attachDepth(d, 64, 48, 0.1, 10.0, DepthLookupOptions{}, f, &st).ok());
  for (size_t i = 0; i + 1 < f.features.size(); ++i) EXPECT_TRUE(std::isnan(f.features[i].depth_m)) << i;
  EXPECT_NEAR(f.features.back().depth_m, 2.0, 1e-9);
  EXPECT_EQ(st.edge, 1);
  EXPECT_EQ(st.no_return, 7);
  EXPECT_EQ(st.with_depth, 1);
}

TEST(DepthLookup, AllInvalidGivesNoDepthsAndNoError) {
  cv::Mat d(48, 64, CV_32FC1, cv::Scalar(0.0f));
  FeatureFrame f = frameAt({{10.0, 10.0}, {20.0, 20.0}});
  DepthLookupStats st;
  EXPECT_TRUE(attachDepth(d, 64, 48, 0.1, 10.0, DepthLookupOptions{}, f, &st).ok());
  EXPECT_TRUE(std::isnan(f.features[0].depth_m) && std::isnan(f.features[1].depth_m));
  EXPECT_EQ(st.no_return, 2);
  cv::Mat nan(48, 64, CV_32FC1, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  EXPECT_TRUE(attachDepth(nan, 64, 48, 0.1, 10.0, DepthLookupOptions{}, f).ok());
  EXPECT_TRUE(std::isnan(f.features[0].depth_m));
}

TEST(DepthLookup, WrongSizeOrTypeIsAnError) {
  FeatureFrame f = frameAt({{10.0, 10.0}});
  f.features[0].depth_m = 3.0;  // a stale value is cleared
  const Status s =
      attachDepth(cv::Mat(24, 32, CV_32FC1, cv::Scalar(1.0f)), 64, 48, 0.1, 10.0, DepthLookupOptions{}, f);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.message().find("is 32x24 but the camera's images are 64x48"), std::string::npos) << s.message();
  EXPECT_TRUE(std::isnan(f.features[0].depth_m));
  const Status t =
      attachDepth(cv::Mat(48, 64, CV_16UC1, cv::Scalar(1000)), 64, 48, 0.1, 10.0, DepthLookupOptions{}, f);
  ASSERT_FALSE(t.ok());
  EXPECT_NE(t.message().find("wrong pixel type"), std::string::npos) << t.message();
  EXPECT_FALSE(attachDepth(cv::Mat(), 64, 48, 0.1, 10.0, DepthLookupOptions{}, f).ok());
}

}  // namespace
}  // namespace msvio
