// The front-end on the real static EuRoC V1_01 start (95 cam0 frames, MAV at rest):
// long tracks, sub-pixel stability, no real feature rejected, bit-for-bit repeatable.
//
// "At rest" is not perfectly still: the whole image drifts by ~1.7 px (median) over the 4.7 s,
// coherently (mostly along y), with the same size with and without CLAHE and matching the
// bias-corrected gyro (docs/frontend.md). So the stability criterion is the displacement of each
// track from its first position after removing that common camera motion with one homography
// on the normalized plane (exact for a rotating camera); the raw displacement is bounded too.

#include <algorithm>
#include <map>

#include <opencv2/calib3d.hpp>

#include <gtest/gtest.h>

#include "frontend/frontend_test_data.h"
#include "msvio/frontend/feature_tracker.h"

namespace msvio {
namespace {

class EurocStatic : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { images_ = new std::vector<test::StampedImage>(test::loadEurocStaticCam0()); }
  static void TearDownTestSuite() {
    delete images_;
    images_ = nullptr;
  }
  static std::vector<test::StampedImage>* images_;

  struct Run {
    std::vector<FeatureFrame> frames;
    FrontendStats totals;
  };

  static Run runAll(const FrontendOptions& opts, bool pass_rotation) {
    Run run;
    const auto cam = Camera::create(test::eurocCam0Calibration());
    EXPECT_TRUE(cam.ok());
    auto tracker = FeatureTracker::create(opts, *cam, 0);
    EXPECT_TRUE(tracker.ok()) << tracker.status().message();
    for (const auto& im : *images_) {
      // The camera is at rest: the gyro-integrated relative rotation is the identity.
      const std::optional<Eigen::Matrix3d> R =
          pass_rotation ? std::optional<Eigen::Matrix3d>(Eigen::Matrix3d::Identity()) : std::nullopt;
      auto f = tracker->process(im.t_ns, im.image, R);
      EXPECT_TRUE(f.ok()) << f.status().message();
      if (!f.ok()) break;
      run.frames.push_back(std::move(*f));
      const FrontendStats& s = tracker->lastStats();
      run.totals.lost_klt += s.lost_klt;
      run.totals.lost_border += s.lost_border;
      run.totals.rejected_fb += s.rejected_fb;
      run.totals.rejected_epipolar += s.rejected_epipolar;
      run.totals.rejected_two_point += s.rejected_two_point;
      run.totals.removed_separation += s.removed_separation;
      run.totals.detected += s.detected;
    }
    return run;
  }
};

std::vector<test::StampedImage>* EurocStatic::images_ = nullptr;

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

TEST_F(EurocStatic, LongStableTracksAndNothingRejected) {
  ASSERT_EQ(images_->size(), 95u) << "expected the 95 cam0 frames under " << test::kEurocStaticCam0;
  for (const bool with_rotation : {false, true}) {
    SCOPED_TRACE(with_rotation ? "gyro-aided 2-point RANSAC on (R = I)" : "no rotation prior");
    FrontendOptions opts;
    ASSERT_EQ(opts.detector.max_features, 150);
    const Run run = runAll(opts, with_rotation);
    ASSERT_EQ(run.frames.size(), 95u);
    EXPECT_EQ(run.frames.front().features.size(), 150u);

    // Tracks alive from the first frame to the last.
    std::map<int64_t, const FeatureObservation*> first;
    for (const auto& f : run.frames.front().features) first[f.id] = &f;
    std::vector<double> disp;
    std::vector<cv::Point2d> xn0, xn1;
    for (const auto& f : run.frames.back().features) {
      const auto it = first.find(f.id);
      if (it == first.end()) continue;
      EXPECT_EQ(f.age, 95);
      disp.push_back((f.px - it->second->px).norm());
      xn0.emplace_back(it->second->xn.x(), it->second->xn.y());
      xn1.emplace_back(f.xn.x(), f.xn.y());
    }
    ASSERT_GE(disp.size(), 120u);
    const double raw_median = median(disp);
    EXPECT_LT(raw_median, 3.0) << "raw median displacement [px] (the camera itself moves ~1.7 px)";

    // Displacement relative to the first position once the camera's own motion is removed.
    const double f_px = 0.5 * (458.654 + 457.296);
    const cv::Mat H = cv::findHomography(xn0, xn1, cv::RANSAC, 2.0 / f_px);
    ASSERT_FALSE(H.empty());
    std::vector<double> resid;
    for (size_t i = 0; i < xn0.size(); ++i) {
      const cv::Mat p = H * (cv::Mat_<double>(3, 1) << xn0[i].x, xn0[i].y, 1.0);
      const double ex = p.at<double>(0) / p.at<double>(2) - xn1[i].x;
      const double ey = p.at<double>(1) / p.at<double>(2) - xn1[i].y;
      resid.push_back(std::hypot(ex, ey) * f_px);
    }
    const double res_median = median(resid);
    EXPECT_LT(res_median, 0.5) << "median displacement from the first position, camera motion removed [px]";

    // RANSAC rejects nothing real: <= 2 % of all track-steps over the run.
    int64_t track_steps = 0;
    for (size_t k = 1; k < run.frames.size(); ++k) track_steps += static_cast<int64_t>(run.frames[k - 1].features.size());
    const int rejected = run.totals.rejected_epipolar + run.totals.rejected_two_point;
    EXPECT_LE(rejected, 0.02 * static_cast<double>(track_steps)) << "RANSAC rejections " << rejected;
    // Unique track ids in every frame and sorted (oldest first).
    int unsorted = 0;
    for (const auto& fr : run.frames) {
      for (size_t i = 1; i < fr.features.size(); ++i) unsorted += fr.features[i - 1].id < fr.features[i].id ? 0 : 1;
    }
    EXPECT_EQ(unsorted, 0);
    // At rest the E.16 velocity is small: median flow well below 1 px per frame.
    std::vector<double> flow;
    int non_positive_quality = 0;
    for (const auto& fr : run.frames) {
      for (const auto& f : fr.features) {
        if (f.age > 1) flow.push_back(f.velocity.norm() * 0.05 * f_px);
        non_positive_quality += f.quality > 0.0 ? 0 : 1;
      }
    }
    EXPECT_LT(median(flow), 0.3) << "median |velocity| x frame period [px]";
    EXPECT_EQ(non_positive_quality, 0);
    std::printf("[static] rotation=%d full-length tracks %zu, raw median displacement %.3f px, after removing the "
                "camera motion %.3f px, median flow %.3f px/frame, rejected %d of %lld, "
                "lost_klt %d, fb %d, border %d, separation %d, detected %d\n",
                with_rotation, disp.size(), raw_median, res_median, median(flow), rejected,
                static_cast<long long>(track_steps),
                run.totals.lost_klt, run.totals.rejected_fb, run.totals.lost_border, run.totals.removed_separation,
                run.totals.detected);
  }
}

TEST_F(EurocStatic, BitForBitDeterministic) {
  ASSERT_GE(images_->size(), 30u);
  FrontendOptions opts;
  const Run a = runAll(opts, true);
  const Run b = runAll(opts, true);
  ASSERT_EQ(a.frames.size(), b.frames.size());
  size_t compared = 0;
  for (size_t k = 0; k < a.frames.size(); ++k) {
    ASSERT_EQ(a.frames[k].features.size(), b.frames[k].features.size()) << "frame " << k;
    for (size_t i = 0; i < a.frames[k].features.size(); ++i) {
      const auto& fa = a.frames[k].features[i];
      const auto& fb = b.frames[k].features[i];
      ASSERT_EQ(fa.id, fb.id);
      ASSERT_EQ(fa.age, fb.age);
      // Exact equality on purpose: offline runs must repeat bit for bit.
      ASSERT_EQ(fa.px.x(), fb.px.x());
      ASSERT_EQ(fa.px.y(), fb.px.y());
      ASSERT_EQ(fa.xn.x(), fb.xn.x());
      ASSERT_EQ(fa.xn.y(), fb.xn.y());
      ASSERT_EQ(fa.velocity.x(), fb.velocity.x());
      ASSERT_EQ(fa.quality, fb.quality);
      ++compared;
    }
  }
  EXPECT_GT(compared, 95u * 120u);
}

}  // namespace
}  // namespace msvio
