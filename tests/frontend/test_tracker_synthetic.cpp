// FeatureTracker on synthetic image motion: tracking accuracy against a known warp, the
// minimum-separation / longer-lived rule, the rig mask, the Shi-Tomasi score, bad input.

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "frontend/frontend_test_data.h"
#include "msvio/frontend/feature_tracker.h"

namespace msvio {
namespace {

constexpr Timestamp kDt = 50'000'000;  // 20 Hz

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

cv::Mat firstEurocImage() {
  const auto frames = test::loadEurocStaticCam0();
  return frames.empty() ? cv::Mat() : frames.front().image;
}

Eigen::Vector2d applyH(const cv::Matx33d& H, const Eigen::Vector2d& p) {
  const cv::Vec3d q = H * cv::Vec3d(p.x(), p.y(), 1.0);
  return {q[0] / q[2], q[1] / q[2]};
}

TEST(TrackerSynthetic, FollowsAKnownHomographyToATenthOfAPixel) {
  const cv::Mat img0 = firstEurocImage();
  ASSERT_FALSE(img0.empty());
  const auto cam = Camera::create(test::eurocCam0Calibration());
  ASSERT_TRUE(cam.ok());
  // Rotation 0.6 deg about the image centre, translation (3.3, -2.7) px, a little perspective.
  const cv::Matx33d T0(1, 0, -376, 0, 1, -240, 0, 0, 1), T1(1, 0, 376, 0, 1, 240, 0, 0, 1);
  const double a = 0.6 * M_PI / 180.0;
  const cv::Matx33d Rz(std::cos(a), -std::sin(a), 3.3, std::sin(a), std::cos(a), -2.7, 2e-6, -1e-6, 1.0);
  const cv::Matx33d H = T1 * Rz * T0;
  cv::Mat img1;
  cv::warpPerspective(img0, img1, cv::Mat(H), img0.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT_101);

  for (const bool fb : {true, false}) {
    SCOPED_TRACE(fb ? "forward-backward on" : "forward-backward off");
    FrontendOptions opts;
    opts.klt.forward_backward_check = fb;
    auto tracker = FeatureTracker::create(opts, *cam, 0);
    ASSERT_TRUE(tracker.ok());
    const auto f0 = tracker->process(kDt, img0);
    const auto f1 = tracker->process(2 * kDt, img1);
    ASSERT_TRUE(f0.ok() && f1.ok());
    std::map<int64_t, const FeatureObservation*> first;
    for (const auto& f : f0->features) first[f.id] = &f;
    std::vector<double> err, vel_err;
    for (const auto& f : f1->features) {
      const auto it = first.find(f.id);
      if (it == first.end()) continue;
      const Eigen::Vector2d expected = applyH(H, it->second->px);
      err.push_back((f.px - expected).norm());
      // E.16 velocity against the velocity implied by the true motion.
      const auto xn_true = cam->pixelToNormalized(expected);
      ASSERT_TRUE(xn_true.has_value());
      const Eigen::Vector2d v_true = (*xn_true - it->second->xn) / toSec(kDt);
      vel_err.push_back((f.velocity - v_true).norm() * toSec(kDt) * 458.0);  // [px per frame]
    }
    ASSERT_GE(err.size(), 135u) << "tracked through the warp";
    EXPECT_LT(median(err), 0.1) << "median tracking error [px]";
    EXPECT_LT(median(vel_err), 0.1) << "median velocity error [px/frame]";
    std::printf("[warp] fb=%d tracked %zu / %zu, median error %.4f px, 90%% %.4f px, rejected fb %d epipolar %d\n",
                fb, err.size(), f0->features.size(), median(err),
                [&] { auto v = err; std::sort(v.begin(), v.end()); return v[v.size() * 9 / 10]; }(),
                tracker->lastStats().rejected_fb, tracker->lastStats().rejected_epipolar);
  }
}

TEST(TrackerSynthetic, RotationPredictionKeepsFastRotationsTracked) {
  // A pure camera rotation of 7 deg between frames (~55 px of flow, more than a 3-level
  // pyramid with a 15 px window captures) rendered as the corresponding homography on an
  // undistorted camera. With the gyro rotation the LK start is nearly right; without it most
  // tracks are lost. The 2-point RANSAC must not reject a pure rotation.
  const cv::Mat img0 = firstEurocImage();
  ASSERT_FALSE(img0.empty());
  CameraCalibration c = test::eurocCam0Calibration();
  c.distortion = DistortionModel::kNone;
  c.distortion_coeffs.clear();
  const auto cam = Camera::create(c);
  const Eigen::Matrix3d R_ck_ck1 =
      Eigen::AngleAxisd(7.0 * M_PI / 180.0, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()).toRotationMatrix();
  Eigen::Matrix3d K;
  K << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1;
  const Eigen::Matrix3d He = K * R_ck_ck1.transpose() * K.inverse();  // pixel k -> pixel k+1
  cv::Matx33d H;
  for (int r = 0; r < 3; ++r)
    for (int q = 0; q < 3; ++q) H(r, q) = He(r, q);
  cv::Mat img1;
  cv::warpPerspective(img0, img1, cv::Mat(H), img0.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT_101);

  std::map<bool, size_t> tracked;
  for (const bool with_gyro : {true, false}) {
    auto tracker = FeatureTracker::create(FrontendOptions(), *cam, 0);
    ASSERT_TRUE(tracker.ok());
    const auto f0 = tracker->process(kDt, img0);
    const auto f1 = with_gyro ? tracker->process(2 * kDt, img1, R_ck_ck1) : tracker->process(2 * kDt, img1);
    ASSERT_TRUE(f0.ok() && f1.ok());
    std::map<int64_t, Eigen::Vector2d> first;
    for (const auto& f : f0->features) first[f.id] = f.px;
    std::vector<double> err;
    int visible = 0;
    for (const auto& f : f0->features) {
      const Eigen::Vector2d p = applyH(H, f.px);
      visible += (p.x() > 10 && p.y() > 10 && p.x() < 741 && p.y() < 469) ? 1 : 0;
    }
    for (const auto& f : f1->features) {
      if (first.count(f.id)) err.push_back((f.px - applyH(H, first[f.id])).norm());
    }
    tracked[with_gyro] = err.size();
    std::printf("[rotation 7 deg] gyro=%d tracked %zu of %d still in view, median error %.3f px, 2-pt rejected %d\n",
                with_gyro, err.size(), visible, median(err), tracker->lastStats().rejected_two_point);
    if (with_gyro) {
      // Survivors of a 7 deg perspective warp: patches deform by up to ~7 %, so LK is less
      // precise than for a shift, and the forward-backward check drops the worst few.
      EXPECT_GE(static_cast<double>(err.size()), 0.8 * visible);
      EXPECT_LT(median(err), 0.25);
      EXPECT_LE(tracker->lastStats().rejected_two_point, 2);
    }
  }
  EXPECT_GT(static_cast<double>(tracked[true]), 1.5 * static_cast<double>(tracked[false]));
}

/// Dark background with bright blurred squares at the given top-left corners (40x40 px).
cv::Mat squares(const std::vector<cv::Point2f>& corners) {
  cv::Mat img(480, 752, CV_8UC1, cv::Scalar(60));
  for (const auto& p : corners) {
    cv::rectangle(img, cv::Rect(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)), 40, 40),
                  cv::Scalar(200), cv::FILLED);
  }
  cv::GaussianBlur(img, img, cv::Size(0, 0), 1.5);
  return img;
}

TEST(TrackerSynthetic, TooCloseTracksKeepTheLongerLived) {
  // Square B (detected first) moves right by 6 px per frame towards square A, which appears
  // at frame 5 and stays still. When B's right corners come within the minimum separation of
  // A's left corners, A's (younger) left corners must go and all of B's stay — even though A
  // is the static, "easy" one.
  CameraCalibration c = test::eurocCam0Calibration();
  c.distortion = DistortionModel::kNone;
  c.distortion_coeffs.clear();
  const auto cam = Camera::create(c);
  FrontendOptions opts;
  opts.detector.min_distance_px = 20.0;
  opts.detector.min_new_features = 1;
  opts.clahe.enabled = false;  // a two-level synthetic image needs no equalization
  auto tracker = FeatureTracker::create(opts, *cam, 0);
  ASSERT_TRUE(tracker.ok());

  std::vector<int64_t> ids_b, ids_a;
  FeatureFrame last;
  int removed = 0;
  double min_pair_dist = 1e9;
  for (int k = 0; k <= 45; ++k) {
    std::vector<cv::Point2f> sq = {cv::Point2f(100.f + 6.f * std::max(0, k - 4), 200.f)};
    if (k >= 5) sq.emplace_back(400.f, 200.f);
    auto f = tracker->process((k + 1) * kDt, squares(sq));
    ASSERT_TRUE(f.ok()) << f.status().message();
    removed += tracker->lastStats().removed_separation;
    if (k == 0) {
      for (const auto& o : f->features) ids_b.push_back(o.id);
    }
    if (k == 5) {
      for (const auto& o : f->features)
        if (std::find(ids_b.begin(), ids_b.end(), o.id) == ids_b.end()) ids_a.push_back(o.id);
    }
    for (size_t i = 0; i < f->features.size(); ++i)
      for (size_t j = i + 1; j < f->features.size(); ++j)
        min_pair_dist = std::min(min_pair_dist, (f->features[i].px - f->features[j].px).norm());
    last = std::move(*f);
  }
  ASSERT_EQ(ids_b.size(), 4u) << "the four corners of square B";
  ASSERT_EQ(ids_a.size(), 4u) << "the four corners of square A";
  // Final frame: B's right edge at x = 100 + 6*41 + 40 = 386, 14 px from A's left edge (400).
  std::map<int64_t, Eigen::Vector2d> out;
  for (const auto& o : last.features) out[o.id] = o.px;
  for (const int64_t id : ids_b) {
    ASSERT_TRUE(out.count(id)) << "B corner " << id << " (older) must survive";
    EXPECT_EQ(std::find_if(last.features.begin(), last.features.end(), [&](const auto& o) { return o.id == id; })->age,
              46);
  }
  int a_left = 0, a_right = 0;
  for (const int64_t id : ids_a) {
    if (out.count(id)) {
      EXPECT_GT(out[id].x(), 420.0) << "only A's right corners may remain";
      ++a_right;
    } else {
      ++a_left;
    }
  }
  EXPECT_EQ(a_left, 2);
  EXPECT_EQ(a_right, 2);
  EXPECT_EQ(removed, 2);
  EXPECT_GE(min_pair_dist, 20.0 - 1e-3) << "no two output features closer than the minimum separation";
  EXPECT_EQ(last.features.size(), 6u) << "no new corner squeezed in next to B";
}

TEST(TrackerSynthetic, MaskKeepsFeaturesOffRigParts) {
  const auto frames = test::loadEurocStaticCam0();
  ASSERT_GE(frames.size(), 10u);
  const auto cam = Camera::create(test::eurocCam0Calibration());
  cv::Mat mask(480, 752, CV_8UC1, cv::Scalar(255));
  mask(cv::Rect(0, 330, 752, 150)).setTo(0);        // "landing gear" across the bottom
  cv::circle(mask, cv::Point(600, 120), 80, cv::Scalar(0), cv::FILLED);  // "propeller"
  auto tracker = FeatureTracker::create(FrontendOptions(), *cam, 0, mask);
  ASSERT_TRUE(tracker.ok()) << tracker.status().message();
  size_t total = 0;
  int inside = 0;
  for (size_t k = 0; k < 10; ++k) {
    const auto f = tracker->process(frames[k].t_ns, frames[k].image);
    ASSERT_TRUE(f.ok());
    for (const auto& o : f->features) {
      ++total;
      const int x = static_cast<int>(std::lround(o.px.x())), y = static_cast<int>(std::lround(o.px.y()));
      inside += mask.at<uint8_t>(y, x) == 0 ? 1 : 0;
      EXPECT_GE(o.px.x(), 8.0 - 0.5);
      EXPECT_LE(o.px.x(), 752 - 1 - 8 + 0.5);
    }
  }
  EXPECT_GT(total, 10u * 100u);
  EXPECT_EQ(inside, 0);
  // A wrong-sized mask is refused.
  EXPECT_FALSE(FeatureTracker::create(FrontendOptions(), *cam, 0, cv::Mat(10, 10, CV_8UC1)).ok());
}

TEST(TrackerSynthetic, ShiTomasiScoreMatchesOpenCv) {
  const cv::Mat img = firstEurocImage();
  ASSERT_FALSE(img.empty());
  for (const int block : {2, 3, 5}) {
    cv::Mat ref, mine;
    cv::cornerMinEigenVal(img, ref, block, 3, cv::BORDER_REFLECT_101);
    std::vector<int32_t> scratch;
    shiTomasiResponse(img, block, mine, scratch);
    double max_ref = 0.0;
    cv::minMaxLoc(ref, nullptr, &max_ref);
    double max_diff = 0.0;
    for (int y = 0; y < img.rows; ++y)
      for (int x = 0; x < img.cols; ++x)
        max_diff = std::max(max_diff, static_cast<double>(std::abs(ref.at<float>(y, x) - mine.at<float>(y, x))));
    EXPECT_LT(max_diff, 1e-5 * max_ref) << "block " << block;
    // The per-point score, at random pixels including the image border.
    std::mt19937 rng(block);
    std::uniform_int_distribution<int> ux(0, img.cols - 1), uy(0, img.rows - 1);
    for (int i = 0; i < 300; ++i) {
      const int x = i < 4 ? (i % 2) * (img.cols - 1) : ux(rng), y = i < 4 ? (i / 2) * (img.rows - 1) : uy(rng);
      const double s = shiTomasiScore(img, cv::Point2f(static_cast<float>(x), static_cast<float>(y)), block);
      ASSERT_NEAR(s, ref.at<float>(y, x), 1e-5 * max_ref) << "block " << block << " at " << x << "," << y;
    }
  }
}

TEST(TrackerSynthetic, ShiTomasiResponseIsTheExactIntegerStructureTensor) {
  // Reference: integer Sobel gradients and block sums computed pixel by pixel (BORDER_REFLECT_101
  // everywhere), one float step. The streamed implementation (and its fused 3x3 path) must give
  // the same floats bit for bit, so that detection does not depend on how the sums are formed.
  auto reflect = [](int i, int n) {
    if (n == 1) return 0;
    while (i < 0 || i >= n) i = i < 0 ? -i : 2 * n - 2 - i;
    return i;
  };
  std::mt19937 rng(11);
  std::vector<cv::Mat> images = {firstEurocImage()};
  ASSERT_FALSE(images[0].empty());
  for (const auto& wh : {std::pair<int, int>{3, 3}, {4, 9}, {7, 5}, {31, 17}}) {
    cv::Mat m(wh.second, wh.first, CV_8UC1);
    std::uniform_int_distribution<int> u(0, 255);
    for (int y = 0; y < m.rows; ++y)
      for (int x = 0; x < m.cols; ++x) m.at<uint8_t>(y, x) = static_cast<uint8_t>(u(rng));
    images.push_back(m);
  }
  int checked = 0;
  for (const cv::Mat& img : images) {
    const int w = img.cols, h = img.rows;
    std::vector<int> gx(static_cast<size_t>(w * h)), gy(gx.size());
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        auto p = [&](int dx, int dy) { return static_cast<int>(img.at<uint8_t>(reflect(y + dy, h), reflect(x + dx, w))); };
        gx[static_cast<size_t>(y * w + x)] = (p(1, -1) - p(-1, -1)) + 2 * (p(1, 0) - p(-1, 0)) + (p(1, 1) - p(-1, 1));
        gy[static_cast<size_t>(y * w + x)] = (p(-1, 1) - p(-1, -1)) + 2 * (p(0, 1) - p(0, -1)) + (p(1, 1) - p(1, -1));
      }
    }
    for (const int block : {2, 3, 5}) {
      cv::Mat mine;
      std::vector<int32_t> scratch;
      shiTomasiResponse(img, block, mine, scratch);
      ASSERT_EQ(mine.size(), img.size());
      const double s = 1.0 / (4.0 * block * 255.0);
      const float scale2 = static_cast<float>(s * s);
      int differ = 0;
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
          int64_t sxx = 0, sxy = 0, syy = 0;
          for (int by = 0; by < block; ++by) {
            for (int bx = 0; bx < block; ++bx) {
              const size_t k = static_cast<size_t>(reflect(y + by - block / 2, h) * w + reflect(x + bx - block / 2, w));
              sxx += gx[k] * gx[k];
              sxy += gx[k] * gy[k];
              syy += gy[k] * gy[k];
            }
          }
          const float a = 0.5f * static_cast<float>(sxx), c = 0.5f * static_cast<float>(syy);
          const float b = static_cast<float>(sxy);
          const float ref = ((a + c) - std::sqrt((a - c) * (a - c) + b * b)) * scale2;
          differ += ref == mine.at<float>(y, x) ? 0 : 1;
          ++checked;
        }
      }
      EXPECT_EQ(differ, 0) << w << "x" << h << " block " << block;
    }
  }
  EXPECT_EQ(checked, 3 * (752 * 480 + 9 + 36 + 35 + 527));
}

TEST(TrackerSynthetic, BadInputLeavesTheTrackerUsable) {
  const auto frames = test::loadEurocStaticCam0();
  ASSERT_GE(frames.size(), 3u);
  const auto cam = Camera::create(test::eurocCam0Calibration());
  auto tracker = FeatureTracker::create(FrontendOptions(), *cam, 3);
  ASSERT_TRUE(tracker.ok());
  const auto f0 = tracker->process(frames[0].t_ns, frames[0].image);
  ASSERT_TRUE(f0.ok());
  EXPECT_EQ(f0->cam_id, 3);

  const auto empty = tracker->process(frames[1].t_ns, cv::Mat());
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.status().message().find("empty image"), std::string::npos);
  EXPECT_FALSE(tracker->process(frames[1].t_ns, cv::Mat(100, 100, CV_8UC1, cv::Scalar(0))).ok());
  EXPECT_FALSE(tracker->process(frames[1].t_ns, cv::Mat(480, 752, CV_16UC1, cv::Scalar(0))).ok());
  const auto old = tracker->process(frames[0].t_ns, frames[1].image);
  ASSERT_FALSE(old.ok());
  EXPECT_NE(old.status().message().find("not after"), std::string::npos);
  Eigen::Matrix3d bad = Eigen::Matrix3d::Identity();
  bad(0, 0) = std::nan("");
  EXPECT_FALSE(tracker->process(frames[1].t_ns, frames[1].image, bad).ok());

  // After the refusals the next good frame continues every track.
  const auto f1 = tracker->process(frames[1].t_ns, frames[1].image);
  ASSERT_TRUE(f1.ok());
  int continued = 0;
  for (const auto& o : f1->features) continued += o.age == 2 ? 1 : 0;
  EXPECT_GE(continued, 145);
  // A colour image is accepted (converted to grey).
  cv::Mat bgr;
  cv::cvtColor(frames[2].image, bgr, cv::COLOR_GRAY2BGR);
  EXPECT_TRUE(tracker->process(frames[2].t_ns, bgr).ok());
  // reset(): no track survives, ids keep increasing.
  tracker->reset();
  const auto f3 = tracker->process(frames[2].t_ns + kDt, frames[2].image);
  ASSERT_TRUE(f3.ok());
  int64_t max_before = 0;
  for (const auto& o : f1->features) max_before = std::max(max_before, o.id);
  for (const auto& o : f3->features) {
    EXPECT_EQ(o.age, 1);
    EXPECT_GT(o.id, max_before);
  }
}

TEST(TrackerSynthetic, ForwardBackwardDropsTracksIntoAnOccluder) {
  // Frame 1 = frame 0 shifted by 2 px, with a 420x300 px block replaced by a different texture
  // (the image flipped) — an object moving in front of the scene. Features under the block
  // have no true match; LK still returns a position for many of them. The forward-backward
  // check must drop most of those, and keep the others.
  const cv::Mat img0 = firstEurocImage();
  ASSERT_FALSE(img0.empty());
  const auto cam = Camera::create(test::eurocCam0Calibration());
  cv::Mat img1;
  const cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, 2.0, 0, 1, 0.0);
  cv::warpAffine(img0, img1, M, img0.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT_101);
  const cv::Rect occ(80, 80, 420, 300);
  cv::Mat flipped;
  cv::flip(img0, flipped, -1);
  flipped(occ).copyTo(img1(occ));

  std::map<bool, int> survivors_inside, survivors_outside;
  for (const bool fb : {true, false}) {
    FrontendOptions opts;
    opts.klt.forward_backward_check = fb;
    opts.outliers.epipolar_model = "none";  // isolate the LK-level check
    auto tracker = FeatureTracker::create(opts, *cam, 0);
    ASSERT_TRUE(tracker.ok());
    const auto f0 = tracker->process(kDt, img0);
    const auto f1 = tracker->process(2 * kDt, img1);
    ASSERT_TRUE(f0.ok() && f1.ok());
    std::map<int64_t, Eigen::Vector2d> first;
    for (const auto& f : f0->features) first[f.id] = f.px;
    int inside0 = 0;
    for (const auto& f : f0->features) {
      // Strictly inside, with a margin of half a window, so the patch is fully occluded.
      inside0 += occ.x + 8 < f.px.x() && f.px.x() < occ.x + occ.width - 8 && occ.y + 8 < f.px.y() &&
                         f.px.y() < occ.y + occ.height - 8
                     ? 1
                     : 0;
    }
    for (const auto& f : f1->features) {
      if (!first.count(f.id)) continue;
      const Eigen::Vector2d p0 = first[f.id];
      const bool inside = occ.x + 8 < p0.x() && p0.x() < occ.x + occ.width - 8 && occ.y + 8 < p0.y() &&
                          p0.y() < occ.y + occ.height - 8;
      (inside ? survivors_inside : survivors_outside)[fb] += 1;
    }
    std::printf("[occluder] fb=%d: %d features under the occluder, %d of them still tracked; %d tracked elsewhere\n", fb,
                inside0, survivors_inside[fb], survivors_outside[fb]);
    if (fb) {
      EXPECT_GE(inside0, 10);
    }
  }
  EXPECT_LT(survivors_inside[true], survivors_inside[false]);
  EXPECT_LE(survivors_inside[true], survivors_inside[false] / 2);
  // "Elsewhere" includes the band along the occluder's edge, where windows are half covered.
  EXPECT_GE(survivors_outside[true], 0.9 * survivors_outside[false]) << "good tracks are kept";
}

TEST(FrontendOptions, ValidationNamesTheField) {
  FrontendOptions o;
  EXPECT_TRUE(validateOptions(o).ok()) << validateOptions(o).message();
  o.klt.window_px = 16;
  EXPECT_NE(validateOptions(o).message().find("klt.window_px"), std::string::npos);
  o = FrontendOptions();
  o.outliers.epipolar_model = "homography";
  EXPECT_NE(validateOptions(o).message().find("outliers.epipolar_model"), std::string::npos);
  o = FrontendOptions();
  o.detector.border_px = 1;
  o.detector.block_size = 5;
  EXPECT_NE(validateOptions(o).message().find("detector.border_px"), std::string::npos);
  o = FrontendOptions();
  o.clahe.clip_limit = -1.0;
  EXPECT_FALSE(validateOptions(o).ok());
  const auto cam = Camera::create(test::eurocCam0Calibration());
  EXPECT_FALSE(FeatureTracker::create(o, *cam, 0).ok());
}

}  // namespace
}  // namespace msvio
