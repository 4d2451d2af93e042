// Synchronized stereo left→right matching (frontend/stereo_matcher.h, thesis 5.1.1).
#include "msvio/frontend/stereo_matcher.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <opencv2/video/tracking.hpp>

#include "msvio/core/so3.h"

namespace msvio {

Result<StereoMatcher> StereoMatcher::create(const StereoMatcherOptions& options,
                                            const CameraCalibration& left, const CameraCalibration& right) {
  if (Status s = validateOptions(options); !s.ok()) return s.withContext("stereo matcher options");
  if (options.window_px % 2 == 0)
    return Status::Errorf("stereo matcher: window_px {} is not odd", options.window_px);
  auto l = Camera::create(left);
  if (!l.ok()) return l.status();
  auto r = Camera::create(right);
  if (!r.ok()) return r.status();
  const Pose T_rl = right.T_bc.inverse() * left.T_bc;
  if (T_rl.p.norm() < 1e-6) return Status::Error("stereo matcher: the two cameras have no baseline");
  return StereoMatcher(options, std::move(*l), std::move(*r), T_rl);
}

StereoMatcher::StereoMatcher(const StereoMatcherOptions& o, Camera left, Camera right, const Pose& T_rl)
    : opts_(o), left_(std::move(left)), right_(std::move(right)), T_rl_(T_rl) {
  // Epipolar constraint of the calibrated pair: f_rᵀ [t]× R f_l = 0 for rays f of one point.
  E_ = skew(T_rl_.p) * T_rl_.R();
}

double StereoMatcher::epipolarErrorPx(const Eigen::Vector2d& xn_l, const Eigen::Vector2d& xn_r) const {
  const Eigen::Vector3d line =
      E_ * Eigen::Vector3d(xn_l.x(), xn_l.y(), 1.0);  // in the right normalized plane
  const double n = line.head<2>().norm();
  if (!(n > 0.0)) return std::numeric_limits<double>::infinity();
  return std::abs(line.dot(Eigen::Vector3d(xn_r.x(), xn_r.y(), 1.0))) / n * right_.calibration().fx;
}

Eigen::Vector2d StereoMatcher::rayDepths(const Eigen::Vector2d& xn_l, const Eigen::Vector2d& xn_r) const {
  // d_l f_l = d_r R_lr f_r + o_r (in the left frame, o_r the right centre): least squares in [d_l, d_r].
  const Eigen::Matrix3d R_lr = T_rl_.R().transpose();
  const Eigen::Vector3d o_r = -(R_lr * T_rl_.p);
  Eigen::Matrix<double, 3, 2> A;
  A.col(0) = Eigen::Vector3d(xn_l.x(), xn_l.y(), 1.0);
  A.col(1) = -(R_lr * Eigen::Vector3d(xn_r.x(), xn_r.y(), 1.0));
  // The z components of f_l and of the rotated f_r are near 1, so the d are near the z-depths.
  return (A.transpose() * A).ldlt().solve(A.transpose() * o_r);
}

Result<FeatureFrame> StereoMatcher::match(const FeatureFrame& left, const cv::Mat& left_image,
                                          const cv::Mat& right_image, int right_cam_id) {
  const auto t0 = std::chrono::steady_clock::now();
  stats_ = StereoMatchStats{};
  const CameraCalibration& lc = left_.calibration();
  const CameraCalibration& rc = right_.calibration();
  if (left_image.type() != CV_8UC1 || left_image.cols != lc.width || left_image.rows != lc.height ||
      right_image.type() != CV_8UC1 || right_image.cols != rc.width || right_image.rows != rc.height) {
    return Status::Errorf("stereo matcher: images must be 8-bit grey of {}x{} (left) and {}x{} (right)",
                          lc.width, lc.height, rc.width, rc.height);
  }
  FeatureFrame out;
  out.t_ns = left.t_ns;
  out.cam_id = right_cam_id;
  out.landmark_cam = left.cam_id;
  // Initial guesses: the left ray at the feature's (or the nominal) depth, seen by the right camera.
  const double border = 0.5 * opts_.window_px;
  pts_l_.clear();
  pts_r_.clear();
  index_.clear();
  for (size_t i = 0; i < left.features.size(); ++i) {
    const FeatureObservation& f = left.features[i];
    const double depth = std::isfinite(f.depth_m) && f.depth_m > 0.0 ? f.depth_m : opts_.nominal_depth_m;
    const Eigen::Vector3d p_r = T_rl_ * (Eigen::Vector3d(f.xn.x(), f.xn.y(), 1.0) * depth);
    const auto guess = right_.project(p_r);
    if (!guess || !right_.inImage(*guess, border)) continue;
    pts_l_.emplace_back(static_cast<float>(f.px.x()), static_cast<float>(f.px.y()));
    pts_r_.emplace_back(static_cast<float>(guess->x()), static_cast<float>(guess->y()));
    index_.push_back(i);
  }
  stats_.candidates = static_cast<int>(index_.size());
  if (index_.empty()) {
    stats_.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return out;
  }
  const cv::Size win(opts_.window_px, opts_.window_px);
  cv::buildOpticalFlowPyramid(left_image, pyr_l_, win, opts_.pyramid_levels, true);
  cv::buildOpticalFlowPyramid(right_image, pyr_r_, win, opts_.pyramid_levels, true);
  const cv::TermCriteria term(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, opts_.max_iterations, 0.01);
  cv::calcOpticalFlowPyrLK(pyr_l_, pyr_r_, pts_l_, pts_r_, st_, err_, win, opts_.pyramid_levels, term,
                           cv::OPTFLOW_USE_INITIAL_FLOW);
  // Backward from the right result, starting at the left feature (its exact answer).
  pts_back_ = pts_l_;
  cv::calcOpticalFlowPyrLK(pyr_r_, pyr_l_, pts_r_, pts_back_, st_back_, err_, win, opts_.pyramid_levels, term,
                           cv::OPTFLOW_USE_INITIAL_FLOW);
  out.features.reserve(index_.size());
  for (size_t k = 0; k < index_.size(); ++k) {
    const Eigen::Vector2d px(pts_r_[k].x, pts_r_[k].y);
    if (!st_[k] || !right_.inImage(px, border)) {
      ++stats_.lost_klt;
      continue;
    }
    const double fb = std::hypot(pts_back_[k].x - pts_l_[k].x, pts_back_[k].y - pts_l_[k].y);
    if (!st_back_[k] || !(fb <= opts_.max_fb_error_px)) {
      ++stats_.rejected_fb;
      continue;
    }
    const auto xn_r = right_.pixelToNormalized(px);
    if (!xn_r) {
      ++stats_.lost_klt;
      continue;
    }
    const FeatureObservation& f = left.features[index_[k]];
    if (!(epipolarErrorPx(f.xn, *xn_r) <= opts_.epipolar_threshold_px)) {
      ++stats_.rejected_epipolar;
      continue;
    }
    // A match on the epipolar line can still be at the wrong depth: the rays must meet in front.
    // Nearly parallel rays (a far point) meet far away or, within the noise, "behind": those are
    // kept when the angle between them is below the epipolar threshold's angle.
    const Eigen::Vector2d d = rayDepths(f.xn, *xn_r);
    const Eigen::Vector3d f_l = Eigen::Vector3d(f.xn.x(), f.xn.y(), 1.0).normalized();
    const Eigen::Vector3d f_r =
        (T_rl_.R().transpose() * Eigen::Vector3d(xn_r->x(), xn_r->y(), 1.0)).normalized();
    const double angle = std::acos(std::clamp(f_l.dot(f_r), -1.0, 1.0));
    const bool far = angle < opts_.epipolar_threshold_px / rc.fx;
    if (!far && !(d.x() >= opts_.min_depth_m && d.y() >= opts_.min_depth_m)) {
      ++stats_.rejected_depth;
      continue;
    }
    FeatureObservation m;
    m.id = f.id;
    m.age = f.age;
    m.px = px;
    m.xn = *xn_r;
    m.quality = f.quality;
    if (!far) m.depth_m = d.x();
    out.features.push_back(m);
  }
  stats_.matched = static_cast<int>(out.features.size());
  stats_.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace msvio
