// Per-camera visual front-end (thesis 3.1); see feature_tracker.h and docs/frontend.md.

#include "msvio/frontend/feature_tracker.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <utility>

#include <opencv2/calib3d.hpp>
#include <opencv2/video/tracking.hpp>

#include "msvio/frontend/two_point_ransac.h"

namespace msvio {
namespace {

using Clock = std::chrono::steady_clock;

double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

/// dst[i] += src[i], i < n (a separate function so that the compiler sees no aliasing).
void addRow(int32_t* __restrict__ dst, const int32_t* __restrict__ src, int n) {
  for (int i = 0; i < n; ++i) dst[i] += src[i];
}

int reflect101(int i, int n) {
  if (n == 1) return 0;
  while (i < 0 || i >= n) i = i < 0 ? -i : 2 * n - 2 - i;
  return i;
}

/// Row r of the 3x3-block Shi-Tomasi sums: 3x3 Sobel gradients (BORDER_REFLECT_101) into
/// gx, gy, then the horizontal three-pixel sums of their products into hxx, hxy, hyy. Plain
/// arguments (no captured references) so that every loop vectorizes.
void sobelProductRow3(const uint8_t* __restrict__ rm, const uint8_t* __restrict__ r0, const uint8_t* __restrict__ rp,
                      int w, int32_t* __restrict__ gx, int32_t* __restrict__ gy, int32_t* __restrict__ hxx,
                      int32_t* __restrict__ hxy, int32_t* __restrict__ hyy) {
  for (int x = 1; x < w - 1; ++x) {
    gx[x] = (rm[x + 1] - rm[x - 1]) + 2 * (r0[x + 1] - r0[x - 1]) + (rp[x + 1] - rp[x - 1]);
    gy[x] = (rp[x - 1] - rm[x - 1]) + 2 * (rp[x] - rm[x]) + (rp[x + 1] - rm[x + 1]);
  }
  for (const int x : {0, w - 1}) {
    const int xm = reflect101(x - 1, w), xp = reflect101(x + 1, w);
    gx[x] = (rm[xp] - rm[xm]) + 2 * (r0[xp] - r0[xm]) + (rp[xp] - rp[xm]);
    gy[x] = (rp[xm] - rm[xm]) + 2 * (rp[x] - rm[x]) + (rp[xp] - rm[xp]);
  }
  for (int x = 1; x < w - 1; ++x) {
    hxx[x] = gx[x - 1] * gx[x - 1] + gx[x] * gx[x] + gx[x + 1] * gx[x + 1];
    hxy[x] = gx[x - 1] * gy[x - 1] + gx[x] * gy[x] + gx[x + 1] * gy[x + 1];
    hyy[x] = gy[x - 1] * gy[x - 1] + gy[x] * gy[x] + gy[x + 1] * gy[x + 1];
  }
  for (const int x : {0, w - 1}) {  // the window's outer column reflects: -1 → 1, w → w-2
    const int xm = reflect101(x - 1, w), xp = reflect101(x + 1, w);
    hxx[x] = gx[xm] * gx[xm] + gx[x] * gx[x] + gx[xp] * gx[xp];
    hxy[x] = gx[xm] * gy[xm] + gx[x] * gy[x] + gx[xp] * gy[xp];
    hyy[x] = gy[xm] * gy[xm] + gy[x] * gy[x] + gy[xp] * gy[xp];
  }
}

/// λ_min of one output row from the three rows of horizontal sums (a, b, c: rows y-1, y, y+1).
void minEigenRow3(const int32_t* __restrict__ axx, const int32_t* __restrict__ axy, const int32_t* __restrict__ ayy,
                  const int32_t* __restrict__ bxx, const int32_t* __restrict__ bxy, const int32_t* __restrict__ byy,
                  const int32_t* __restrict__ cxx, const int32_t* __restrict__ cxy, const int32_t* __restrict__ cyy,
                  int w, float scale2, float* __restrict__ e) {
  for (int x = 0; x < w; ++x) {
    const float a = 0.5f * static_cast<float>(axx[x] + bxx[x] + cxx[x]);
    const float c = 0.5f * static_cast<float>(ayy[x] + byy[x] + cyy[x]);
    const float bb = static_cast<float>(axy[x] + bxy[x] + cxy[x]);
    e[x] = ((a + c) - std::sqrt((a - c) * (a - c) + bb * bb)) * scale2;
  }
}

/// shiTomasiResponse for the default 3x3 block: the same integer sums (so the same floats),
/// with the loops fused so that each row is read and written a few times instead of ~20
/// (Sobel and three-pixel sums of the products per input row; three-row sums and the
/// eigenvalue in one pass per output row). Needs w, h >= 3.
void shiTomasiResponse3(const cv::Mat& image, cv::Mat& out, std::vector<int32_t>& scratch) {
  const int w = image.cols, h = image.rows;
  const double s = 1.0 / (4.0 * 3 * 255.0);  // as the general path with block_size 3
  const float scale2 = static_cast<float>(s * s);
  const size_t W = static_cast<size_t>(w);
  // Layout: gx | gy | 3 ring slots x (hxx | hxy | hyy).
  scratch.resize(W * 11);
  int32_t* const gx = scratch.data();
  int32_t* const gy = gx + W;
  int32_t* const ring = gy + W;
  int tags[3] = {-1, -1, -1};
  int32_t* planes[3][3];
  for (int slot = 0; slot < 3; ++slot) {
    for (int c = 0; c < 3; ++c) planes[slot][c] = ring + W * static_cast<size_t>(3 * slot + c);
  }
  auto row = [&](int r) -> int {
    const int slot = r % 3;
    if (tags[slot] != r) {
      tags[slot] = r;
      sobelProductRow3(image.ptr<uint8_t>(reflect101(r - 1, h)), image.ptr<uint8_t>(r),
                       image.ptr<uint8_t>(reflect101(r + 1, h)), w, gx, gy, planes[slot][0], planes[slot][1],
                       planes[slot][2]);
    }
    return slot;
  };
  out.create(h, w, CV_32F);
  for (int y = 0; y < h; ++y) {
    const int a = row(reflect101(y - 1, h)), b = row(y), c = row(reflect101(y + 1, h));
    minEigenRow3(planes[a][0], planes[a][1], planes[a][2], planes[b][0], planes[b][1], planes[b][2], planes[c][0],
                 planes[c][1], planes[c][2], w, scale2, out.ptr<float>(y));
  }
}

}  // namespace

double shiTomasiScore(const cv::Mat& image, const cv::Point2f& p, int block_size) {
  // Replicates cv::cornerMinEigenVal(image, dst, block_size, 3): Sobel derivatives scaled by
  // 1 / (4 · block_size · 255), their products summed over the block (anchor block_size / 2),
  // λ_min = (a + c) - sqrt((a - c)² + b²) with a = Σdx²/2, b = Σdxdy, c = Σdy²/2.
  const int w = image.cols, h = image.rows;
  const int x0 = static_cast<int>(std::lround(p.x)), y0 = static_cast<int>(std::lround(p.y));
  const int anchor = block_size / 2;
  const double scale = 1.0 / (4.0 * block_size * 255.0);
  double sxx = 0.0, sxy = 0.0, syy = 0.0;
  for (int by = 0; by < block_size; ++by) {
    const int y = reflect101(y0 + by - anchor, h);
    const int ym = reflect101(y - 1, h), yp = reflect101(y + 1, h);
    const uint8_t* rm = image.ptr<uint8_t>(ym);
    const uint8_t* r0 = image.ptr<uint8_t>(y);
    const uint8_t* rp = image.ptr<uint8_t>(yp);
    for (int bx = 0; bx < block_size; ++bx) {
      const int x = reflect101(x0 + bx - anchor, w);
      const int xm = reflect101(x - 1, w), xp = reflect101(x + 1, w);
      const double dx = ((rm[xp] - rm[xm]) + 2.0 * (r0[xp] - r0[xm]) + (rp[xp] - rp[xm])) * scale;
      const double dy = ((rp[xm] - rm[xm]) + 2.0 * (rp[x] - rm[x]) + (rp[xp] - rm[xp])) * scale;
      sxx += dx * dx;
      sxy += dx * dy;
      syy += dy * dy;
    }
  }
  const double a = 0.5 * sxx, b = sxy, c = 0.5 * syy;
  return (a + c) - std::sqrt((a - c) * (a - c) + b * b);
}

void shiTomasiResponse(const cv::Mat& image, int block_size, cv::Mat& out, std::vector<int32_t>& scratch) {
  if (block_size == 3 && image.cols >= 3 && image.rows >= 3) return shiTomasiResponse3(image, out, scratch);
  // Integer Sobel gradients and structure-tensor sums (exact, so the result does not depend on
  // summation order), one float step at the end. Planar rows keep the loops vectorizable.
  const int w = image.cols, h = image.rows, b = block_size, anchor = block_size / 2;
  const double s = 1.0 / (4.0 * b * 255.0);  // cv::cornerEigenValsVecs' gradient scale
  const float scale2 = static_cast<float>(s * s);
  out.create(h, w, CV_32F);
  const size_t W = static_cast<size_t>(w);
  const int slots = b + 1;
  // Layout: 3 planes x (slots cached H rows) | gx | gy | pxx | pxy | pyy | sxx | sxy | syy.
  scratch.resize(W * static_cast<size_t>(3 * slots + 8));
  int32_t* base = scratch.data();
  int32_t* gx = base + W * static_cast<size_t>(3 * slots);
  int32_t* gy = gx + W;
  int32_t* pxx = gy + W;
  int32_t* pxy = pxx + W;
  int32_t* pyy = pxy + W;
  int32_t* sxx = pyy + W;
  int32_t* sxy = sxx + W;
  int32_t* syy = sxy + W;
  int tags[64];
  for (int i = 0; i < slots; ++i) tags[i] = -1;
  auto plane = [&](int slot, int c) { return base + W * static_cast<size_t>(3 * slot + c); };
  auto hrow = [&](int r) -> int {
    const int slot = r % slots;
    if (tags[slot] == r) return slot;
    tags[slot] = r;
    const uint8_t* rm = image.ptr<uint8_t>(reflect101(r - 1, h));
    const uint8_t* r0 = image.ptr<uint8_t>(r);
    const uint8_t* rp = image.ptr<uint8_t>(reflect101(r + 1, h));
    for (int x = 1; x < w - 1; ++x) {  // 3x3 Sobel
      gx[x] = (rm[x + 1] - rm[x - 1]) + 2 * (r0[x + 1] - r0[x - 1]) + (rp[x + 1] - rp[x - 1]);
      gy[x] = (rp[x - 1] - rm[x - 1]) + 2 * (rp[x] - rm[x]) + (rp[x + 1] - rm[x + 1]);
    }
    for (const int x : {0, w - 1}) {  // BORDER_REFLECT_101 columns
      const int xm = reflect101(x - 1, w), xp = reflect101(x + 1, w);
      gx[x] = (rm[xp] - rm[xm]) + 2 * (r0[xp] - r0[xm]) + (rp[xp] - rp[xm]);
      gy[x] = (rp[xm] - rm[xm]) + 2 * (rp[x] - rm[x]) + (rp[xp] - rm[xp]);
    }
    for (int x = 0; x < w; ++x) {
      pxx[x] = gx[x] * gx[x];
      pxy[x] = gx[x] * gy[x];
      pyy[x] = gy[x] * gy[x];
    }
    int32_t* hxx = plane(slot, 0);
    int32_t* hxy = plane(slot, 1);
    int32_t* hyy = plane(slot, 2);
    const int x_lo = anchor, x_hi = w - b + anchor;  // windows fully inside the row
    std::fill(hxx, hxx + w, 0);
    std::fill(hxy, hxy + w, 0);
    std::fill(hyy, hyy + w, 0);
    const int n_in = x_hi - x_lo + 1;
    for (int j = 0; j < b; ++j) {  // j outer, x inner: vectorizable
      addRow(hxx + x_lo, pxx + x_lo + j - anchor, n_in);
      addRow(hxy + x_lo, pxy + x_lo + j - anchor, n_in);
      addRow(hyy + x_lo, pyy + x_lo + j - anchor, n_in);
    }
    for (int x = 0; x < w; ++x) {
      if (x >= x_lo && x <= x_hi) continue;
      int32_t a0 = 0, a1 = 0, a2 = 0;
      for (int j = 0; j < b; ++j) {
        const int xx = reflect101(x + j - anchor, w);
        a0 += pxx[xx];
        a1 += pxy[xx];
        a2 += pyy[xx];
      }
      hxx[x] = a0;
      hxy[x] = a1;
      hyy[x] = a2;
    }
    return slot;
  };
  for (int y = 0; y < h; ++y) {
    std::fill(sxx, sxx + w, 0);
    std::fill(sxy, sxy + w, 0);
    std::fill(syy, syy + w, 0);
    for (int i = 0; i < b; ++i) {
      const int slot = hrow(reflect101(y + i - anchor, h));
      addRow(sxx, plane(slot, 0), w);
      addRow(sxy, plane(slot, 1), w);
      addRow(syy, plane(slot, 2), w);
    }
    float* __restrict__ e = out.ptr<float>(y);
    const int32_t* __restrict__ ixx = sxx;
    const int32_t* __restrict__ ixy = sxy;
    const int32_t* __restrict__ iyy = syy;
    for (int x = 0; x < w; ++x) {
      const float a = 0.5f * static_cast<float>(ixx[x]), c = 0.5f * static_cast<float>(iyy[x]);
      const float bb = static_cast<float>(ixy[x]);
      e[x] = ((a + c) - std::sqrt((a - c) * (a - c) + bb * bb)) * scale2;
    }
  }
}

Result<FeatureTracker> FeatureTracker::create(const FrontendOptions& options, const Camera& camera, int cam_id,
                                              const cv::Mat& mask) {
  if (Status s = validateOptions(options); !s.ok()) return s.withContext("frontend options");
  if (!mask.empty()) {
    if (mask.type() != CV_8UC1 || mask.cols != camera.width() || mask.rows != camera.height()) {
      return Status::Errorf("frontend mask of camera {}: expected CV_8UC1 {}x{}, got type {} {}x{}", cam_id,
                            camera.width(), camera.height(), mask.type(), mask.cols, mask.rows);
    }
  }
  if (camera.width() <= 2 * options.detector.border_px || camera.height() <= 2 * options.detector.border_px) {
    return Status::Errorf("frontend of camera {}: image {}x{} smaller than twice the border margin {} px", cam_id,
                          camera.width(), camera.height(), options.detector.border_px);
  }
  return FeatureTracker(options, camera, cam_id, mask);
}

FeatureTracker::FeatureTracker(const FrontendOptions& options, const Camera& camera, int cam_id, const cv::Mat& mask)
    : opts_(options), camera_(camera), cam_id_(cam_id), clahe_(options.clahe.clip_limit, options.clahe.tile_grid) {
  const CameraCalibration& c = camera_.calibration();
  focal_px_ = 0.5 * (c.fx + c.fy);
  base_mask_ = cv::Mat(camera_.height(), camera_.width(), CV_8UC1, cv::Scalar(0));
  const int b = opts_.detector.border_px;
  base_mask_(cv::Rect(b, b, camera_.width() - 2 * b, camera_.height() - 2 * b)).setTo(255);
  if (!mask.empty()) base_mask_.setTo(0, mask == 0);
  const size_t n = static_cast<size_t>(opts_.detector.max_features);
  tracks_.reserve(2 * n);
  new_tracks_.reserve(2 * n);
}

void FeatureTracker::reset() {
  tracks_.clear();
  have_prev_ = false;
}

bool FeatureTracker::usable(const cv::Point2f& p) const {
  if (!(std::isfinite(p.x) && std::isfinite(p.y))) return false;
  const int x = static_cast<int>(std::lround(p.x)), y = static_cast<int>(std::lround(p.y));
  if (x < 0 || y < 0 || x >= base_mask_.cols || y >= base_mask_.rows) return false;
  return base_mask_.at<uint8_t>(y, x) != 0;
}

Result<FeatureFrame> FeatureTracker::process(Timestamp t_ns, const cv::Mat& image,
                                             const std::optional<Eigen::Matrix3d>& R_ck_ck1) {
  // Validate everything before touching the state, so a bad image leaves the tracker intact.
  if (image.empty()) return Status::Errorf("frontend camera {}: empty image at t = {} ns", cam_id_, t_ns);
  if (image.cols != camera_.width() || image.rows != camera_.height()) {
    return Status::Errorf("frontend camera {}: image at t = {} ns is {}x{}, calibration says {}x{}", cam_id_, t_ns,
                          image.cols, image.rows, camera_.width(), camera_.height());
  }
  if (image.type() != CV_8UC1 && image.type() != CV_8UC3) {
    return Status::Errorf("frontend camera {}: image at t = {} ns has OpenCV type {}, expected 8-bit grey or BGR",
                          cam_id_, t_ns, image.type());
  }
  if (have_prev_ && t_ns <= prev_t_ns_) {
    return Status::Errorf("frontend camera {}: image time {} ns is not after the previous {} ns", cam_id_, t_ns,
                          prev_t_ns_);
  }
  if (R_ck_ck1 && !R_ck_ck1->allFinite()) {
    return Status::Errorf("frontend camera {}: relative rotation at t = {} ns is not finite", cam_id_, t_ns);
  }

  const auto t_start = Clock::now();
  stats_ = FrontendStats();
  const double dt_s = have_prev_ ? toSec(t_ns - prev_t_ns_) : 0.0;

  // 1. Contrast-limited adaptive histogram equalization (3.1.4).
  auto t0 = Clock::now();
  const cv::Mat* grey = &image;
  if (image.type() == CV_8UC3) {
    cv::cvtColor(image, gray_, cv::COLOR_BGR2GRAY);
    grey = &gray_;
  }
  if (opts_.clahe.enabled) {
    clahe_.apply(*grey, eq_);
  } else {
    grey->copyTo(eq_);
  }
  stats_.ms_clahe = msSince(t0);

  // 2. Optical-flow pyramid with derivatives, kept as the next frame's "previous" (3.1.4).
  t0 = Clock::now();
  const cv::Size win(opts_.klt.window_px, opts_.klt.window_px);
  cv::buildOpticalFlowPyramid(eq_, cur_pyr_, win, opts_.klt.pyramid_levels, true);
  stats_.ms_pyramid = msSince(t0);

  // 3. Pyramidal LK (3.1.2), then the two RANSAC stages (3.1.2 footnote, 3.1.3).
  stats_.tracks_in = static_cast<int>(tracks_.size());
  if (have_prev_ && !tracks_.empty()) {
    t0 = Clock::now();
    trackExisting(R_ck_ck1);
    stats_.ms_klt = msSince(t0);
    t0 = Clock::now();
    rejectEpipolar();
    if (R_ck_ck1 && opts_.outliers.two_point_ransac) rejectTwoPoint(*R_ck_ck1);
    stats_.ms_ransac = msSince(t0);
  } else {
    tracks_.clear();
  }

  // 4. Minimum separation (longer-lived wins, 3.1.4) and Shi-Tomasi top-up (3.1.1).
  t0 = Clock::now();
  enforceSeparation();
  detect();
  stats_.ms_detect = msSince(t0);

  // 5. Output: velocity (E.16) and quality.
  FeatureFrame frame;
  frame.t_ns = t_ns;
  frame.cam_id = cam_id_;
  frame.features.resize(tracks_.size());
  for (size_t i = 0; i < tracks_.size(); ++i) {
    const Track& tr = tracks_[i];
    FeatureObservation& f = frame.features[i];
    f.id = tr.id;
    f.age = tr.age;
    f.px = Eigen::Vector2d(tr.px.x, tr.px.y);
    f.xn = tr.xn;
    if (tr.age > 1 && dt_s > 0.0) f.velocity = (tr.xn - tr.xn_prev) / dt_s;  // eq. E.16
    f.quality = shiTomasiScore(eq_, tr.px, opts_.detector.block_size);
  }
  stats_.features_out = static_cast<int>(tracks_.size());

  std::swap(prev_pyr_, cur_pyr_);
  have_prev_ = true;
  prev_t_ns_ = t_ns;
  stats_.ms_total = msSince(t_start);
  return frame;
}

void FeatureTracker::trackExisting(const std::optional<Eigen::Matrix3d>& R_ck_ck1) {
  const size_t n = tracks_.size();
  pts_prev_.resize(n);
  pts_cur_.resize(n);
  for (size_t i = 0; i < n; ++i) pts_prev_[i] = tracks_[i].px;

  int flags = 0;
  if (R_ck_ck1 && opts_.klt.predict_with_rotation) {
    // Start LK where the rotation alone would move each feature: the bearing in frame k+1 is
    // R_{c_k c_{k+1}}ᵀ [xn; 1]. Translation-induced flow is left to LK.
    const Eigen::Matrix3d R_k1k = R_ck_ck1->transpose();
    for (size_t i = 0; i < n; ++i) {
      pts_cur_[i] = pts_prev_[i];
      const Eigen::Vector3d v = R_k1k * Eigen::Vector3d(tracks_[i].xn.x(), tracks_[i].xn.y(), 1.0);
      if (v.z() > 0.1) {
        const Eigen::Vector2d uv = camera_.normalizedToPixel(v.head<2>() / v.z());
        if (camera_.inImage(uv)) pts_cur_[i] = cv::Point2f(static_cast<float>(uv.x()), static_cast<float>(uv.y()));
      }
    }
    flags = cv::OPTFLOW_USE_INITIAL_FLOW;
  }
  const cv::Size win(opts_.klt.window_px, opts_.klt.window_px);
  const cv::TermCriteria term(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, opts_.klt.max_iterations,
                              opts_.klt.epsilon);
  if (flags == 0) {
    cv::calcOpticalFlowPyrLK(prev_pyr_, cur_pyr_, pts_prev_, pts_cur_, st_, err_, win, opts_.klt.pyramid_levels, term,
                             flags, opts_.klt.min_eig_threshold);
  } else {
    // From a gyro-predicted start the coarse levels only add the risk of diverging on blurred
    // patches: track on few levels, then retry the failures from scratch on the full pyramid.
    cv::calcOpticalFlowPyrLK(prev_pyr_, cur_pyr_, pts_prev_, pts_cur_, st_, err_, win,
                             std::min(opts_.klt.predicted_pyramid_levels, opts_.klt.pyramid_levels), term, flags,
                             opts_.klt.min_eig_threshold);
    retry_idx_.clear();
    retry_prev_.clear();
    for (size_t i = 0; i < n; ++i) {
      if (!st_[i]) {
        retry_idx_.push_back(i);
        retry_prev_.push_back(pts_prev_[i]);
      }
    }
    if (!retry_idx_.empty()) {
      cv::calcOpticalFlowPyrLK(prev_pyr_, cur_pyr_, retry_prev_, retry_cur_, retry_st_, err_, win,
                               opts_.klt.pyramid_levels, term, 0, opts_.klt.min_eig_threshold);
      for (size_t j = 0; j < retry_idx_.size(); ++j) {
        pts_cur_[retry_idx_[j]] = retry_cur_[j];
        st_[retry_idx_[j]] = retry_st_[j];
      }
    }
  }
  if (opts_.klt.forward_backward_check) {
    pts_back_ = pts_prev_;  // the true answer of the backward pass: a good start
    cv::calcOpticalFlowPyrLK(cur_pyr_, prev_pyr_, pts_cur_, pts_back_, st_back_, err_, win,
                             std::min(opts_.klt.fb_pyramid_levels, opts_.klt.pyramid_levels),
                             term, cv::OPTFLOW_USE_INITIAL_FLOW, opts_.klt.min_eig_threshold);
  }
  const float fb2 = static_cast<float>(opts_.klt.fb_threshold_px * opts_.klt.fb_threshold_px);

  new_tracks_.clear();
  for (size_t i = 0; i < n; ++i) {
    if (!st_[i]) {
      ++stats_.lost_klt;
      continue;
    }
    const cv::Point2f& p = pts_cur_[i];
    if (!usable(p)) {
      ++stats_.lost_border;
      continue;
    }
    if (opts_.klt.forward_backward_check) {
      const cv::Point2f d = pts_back_[i] - pts_prev_[i];
      if (!st_back_[i] || !(d.x * d.x + d.y * d.y <= fb2)) {
        ++stats_.rejected_fb;
        continue;
      }
    }
    const auto xn = camera_.pixelToNormalized(Eigen::Vector2d(p.x, p.y));
    if (!xn) {
      ++stats_.lost_border;
      continue;
    }
    Track t = tracks_[i];
    t.age += 1;
    t.px = p;
    t.xn_prev = t.xn;
    t.xn = *xn;
    new_tracks_.push_back(t);
  }
  tracks_.swap(new_tracks_);
}

void FeatureTracker::rejectEpipolar() {
  const OutlierOptions& o = opts_.outliers;
  const size_t n = tracks_.size();
  if (o.epipolar_model == "none" || n < static_cast<size_t>(o.min_points)) return;
  // The epipolar geometry of (nearly) identical point sets is undetermined: the 5/7-point
  // solvers return arbitrary models and RANSAC would throw away good tracks. Below the inlier
  // threshold of median flow there is nothing this stage can tell apart; skip it.
  std::vector<float>& flow = err_;  // reuse a scratch buffer
  flow.resize(n);
  for (size_t i = 0; i < n; ++i) flow[i] = static_cast<float>((tracks_[i].xn - tracks_[i].xn_prev).norm() * focal_px_);
  std::nth_element(flow.begin(), flow.begin() + n / 2, flow.end());
  if (flow[n / 2] < o.epipolar_threshold_px) return;

  std::vector<cv::Point2d> a(n), b(n);
  const CameraCalibration& c = camera_.calibration();
  const bool essential = o.epipolar_model == "essential";
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& p = tracks_[i].xn_prev;
    const Eigen::Vector2d& q = tracks_[i].xn;
    if (essential) {
      a[i] = cv::Point2d(p.x(), p.y());
      b[i] = cv::Point2d(q.x(), q.y());
    } else {  // undistorted pixels of an ideal pinhole with the mean focal length
      a[i] = cv::Point2d(focal_px_ * p.x() + c.cx, focal_px_ * p.y() + c.cy);
      b[i] = cv::Point2d(focal_px_ * q.x() + c.cx, focal_px_ * q.y() + c.cy);
    }
  }
  cv::Mat inlier;
  cv::setRNGSeed(o.seed);  // OpenCV's RANSAC draws from cv::theRNG() in some versions
  cv::Mat model;
  if (essential) {
    model = cv::findEssentialMat(a, b, cv::Mat::eye(3, 3, CV_64F), cv::RANSAC, o.confidence,
                                 o.epipolar_threshold_px / focal_px_, o.max_iterations, inlier);
  } else {
    model = cv::findFundamentalMat(a, b, cv::FM_RANSAC, o.epipolar_threshold_px, o.confidence, o.max_iterations, inlier);
  }
  if (model.empty() || inlier.total() != n) return;  // no model: keep every track
  const uint8_t* in = inlier.ptr<uint8_t>();
  size_t k = 0;
  for (size_t i = 0; i < n; ++i) {
    if (in[i]) {
      tracks_[k++] = tracks_[i];
    } else {
      ++stats_.rejected_epipolar;
    }
  }
  tracks_.resize(k);
}

void FeatureTracker::rejectTwoPoint(const Eigen::Matrix3d& R_ck_ck1) {
  const OutlierOptions& o = opts_.outliers;
  const size_t n = tracks_.size();
  if (n < 2) return;
  xn_a_.resize(n);
  xn_b_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    xn_a_[i] = tracks_[i].xn_prev;
    xn_b_[i] = tracks_[i].xn;
  }
  TwoPointRansacOptions ro;
  ro.threshold_rad = o.two_point_threshold_px / focal_px_;
  ro.confidence = o.confidence;
  ro.max_iterations = o.two_point_max_iterations;
  ro.cheirality_min_parallax_rad = o.cheirality_min_parallax_px / focal_px_;
  ro.seed = static_cast<uint32_t>(o.seed);
  const auto res = twoPointRansac(xn_a_, xn_b_, R_ck_ck1, ro);
  if (!res.ok()) return;  // inputs are finite by construction; keep everything if not
  size_t k = 0;
  for (size_t i = 0; i < n; ++i) {
    if (res->inlier[i]) {
      tracks_[k++] = tracks_[i];
    } else {
      ++stats_.rejected_two_point;
    }
  }
  tracks_.resize(k);
}

void FeatureTracker::enforceSeparation() {
  // tracks_ is sorted by id; every live track has been seen in every frame since it was
  // detected, so id order is age order (oldest first) and a greedy pass keeps the longer-lived
  // of any two tracks closer than the minimum separation (3.1.4).
  const double r = opts_.detector.min_distance_px;
  const float r2 = static_cast<float>(r * r);
  size_t k = 0;
  for (size_t i = 0; i < tracks_.size(); ++i) {
    const cv::Point2f p = tracks_[i].px;
    bool keep = true;
    for (size_t j = 0; j < k && keep; ++j) {
      const cv::Point2f d = tracks_[j].px - p;
      keep = d.x * d.x + d.y * d.y >= r2;
    }
    if (!keep) {
      ++stats_.removed_separation;
      continue;
    }
    tracks_[k++] = tracks_[i];
  }
  tracks_.resize(k);
}

void FeatureTracker::detect() {
  const int deficit = opts_.detector.max_features - static_cast<int>(tracks_.size());
  if (deficit <= 0) return;
  if (deficit < opts_.detector.min_new_features && !tracks_.empty()) return;
  // Shi-Tomasi corners as cv::goodFeaturesToTrack selects them: response above quality_level
  // times the best allowed response, 3x3 local maxima, strongest first, each at least
  // min_distance_px from the corners accepted before it. det_mask_ keeps them off the existing
  // tracks' discs (3.1.1), the border and the rig mask; it is drawn only here, on the frames
  // that detect.
  base_mask_.copyTo(det_mask_);
  const int radius = static_cast<int>(std::ceil(opts_.detector.min_distance_px));
  for (const Track& t : tracks_) {
    cv::circle(det_mask_, cv::Point(static_cast<int>(std::lround(t.px.x)), static_cast<int>(std::lround(t.px.y))),
               radius, cv::Scalar(0), cv::FILLED);
  }
  shiTomasiResponse(eq_, opts_.detector.block_size, eig_, eig_scratch_);
  const int w = eq_.cols, h = eq_.rows;
  const size_t W = static_cast<size_t>(w);
  // Best allowed response: the masked row first (e where allowed, else +0: a bitwise AND, which
  // vectorizes where a select on the mask does not), then eight independent running maxima (one
  // running maximum is a serial dependency the compiler may not reorder); max is exact, so the
  // order does not matter.
  constexpr int kLanes = 8;
  float lane_max[kLanes] = {0.f, 0.f, 0.f, 0.f, 0.f, 0.f, 0.f, 0.f};
  nms_rows_.resize(3 * W);
  float* __restrict__ masked = nms_rows_.data();
  for (int y = 0; y < h; ++y) {
    const float* __restrict__ e = eig_.ptr<float>(y);
    const uint8_t* __restrict__ m = det_mask_.ptr<uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      uint32_t bits;
      std::memcpy(&bits, e + x, sizeof(bits));
      bits &= 0u - static_cast<uint32_t>(m[x] != 0);
      std::memcpy(masked + x, &bits, sizeof(bits));
    }
    int x = 0;
    for (; x + kLanes <= w; x += kLanes) {
      for (int j = 0; j < kLanes; ++j) lane_max[j] = masked[x + j] > lane_max[j] ? masked[x + j] : lane_max[j];
    }
    for (; x < w; ++x) lane_max[0] = std::max(lane_max[0], masked[x]);
  }
  float max_val = 0.f;
  for (const float v : lane_max) max_val = std::max(max_val, v);
  if (!(max_val > 0.f)) return;
  const float thresh = static_cast<float>(max_val * opts_.detector.quality_level);
  // Candidates: allowed, at least thresh, and a 3x3 local maximum (ties allowed, as
  // cv::goodFeaturesToTrack's dilate test): v >= the maximum of its 3x3 neighbourhood. The
  // neighbourhood maximum is separable (row maxima of three pixels, then their maximum over
  // three rows, a ring of three row buffers), and each row's test is computed branch-free into
  // flags that are then scanned eight at a time (few pixels pass: ~2 %).
  nms_flags_.resize(W + 8);
  auto rowMax = [&](int r) {  // ring slot r % 3: max(e[x-1], e[x], e[x+1]), 1 <= x <= w-2
    float* __restrict__ out = nms_rows_.data() + W * static_cast<size_t>(r % 3);
    const float* __restrict__ e = eig_.ptr<float>(r);
    for (int x = 1; x < w - 1; ++x) {
      const float a = e[x - 1] > e[x] ? e[x - 1] : e[x];
      out[x] = a > e[x + 1] ? a : e[x + 1];
    }
  };
  candidates_.clear();
  if (h >= 3 && w >= 3) {
    rowMax(0);
    rowMax(1);
  }
  for (int y = 1; y < h - 1; ++y) {
    rowMax(y + 1);
    const float* __restrict__ e = eig_.ptr<float>(y);
    const uint8_t* __restrict__ m = det_mask_.ptr<uint8_t>(y);
    const float* __restrict__ up = nms_rows_.data() + W * static_cast<size_t>((y - 1) % 3);
    const float* __restrict__ mid = nms_rows_.data() + W * static_cast<size_t>(y % 3);
    const float* __restrict__ dn = nms_rows_.data() + W * static_cast<size_t>((y + 1) % 3);
    uint8_t* __restrict__ flag = nms_flags_.data();
    for (int x = 1; x < w - 1; ++x) {
      const float a = up[x] > mid[x] ? up[x] : mid[x];
      const float nb = a > dn[x] ? a : dn[x];
      const float v = e[x];
      flag[x] = static_cast<uint8_t>((m[x] != 0) & (v >= thresh) & (v >= nb));
    }
    flag[0] = 0;
    std::fill(flag + w - 1, flag + w + 8, uint8_t{0});
    for (int x = 0; x < w - 1; x += 8) {
      uint64_t word;
      std::memcpy(&word, flag + x, sizeof(word));
      if (word == 0) continue;
      for (int j = x; j < x + 8; ++j) {
        if (flag[j]) candidates_.push_back({e[j], y * w + j});
      }
    }
  }
  // Strongest first; ties by raster order so that the result never depends on the sort. Only
  // the first few candidates are usually taken (the deficit, ~10-20 of ~7000 on a textured
  // scene): a heap hands them out in that order without sorting all of them. (score, index) is
  // a strict total order, so this order is exactly the sorted one.
  const auto lower_priority = [](const Candidate& a, const Candidate& b) {
    return a.score < b.score || (a.score == b.score && a.index > b.index);
  };
  std::make_heap(candidates_.begin(), candidates_.end(), lower_priority);
  auto heap_end = candidates_.end();

  const double min_d = opts_.detector.min_distance_px;
  const float min_d2 = static_cast<float>(min_d * min_d);
  const int cell = std::max(1, static_cast<int>(std::ceil(min_d)));
  const int gw = (w + cell - 1) / cell, gh = (h + cell - 1) / cell;
  grid_.resize(static_cast<size_t>(gw * gh));
  for (auto& g : grid_) g.clear();
  int added = 0;
  while (added < deficit && heap_end != candidates_.begin()) {
    std::pop_heap(candidates_.begin(), heap_end, lower_priority);
    --heap_end;
    const Candidate& c = *heap_end;
    const cv::Point2f p(static_cast<float>(c.index % w), static_cast<float>(c.index / w));
    const int gx = static_cast<int>(p.x) / cell, gy = static_cast<int>(p.y) / cell;
    bool ok = true;
    for (int yy = std::max(0, gy - 1); yy <= std::min(gh - 1, gy + 1) && ok; ++yy) {
      for (int xx = std::max(0, gx - 1); xx <= std::min(gw - 1, gx + 1) && ok; ++xx) {
        for (const cv::Point2f& q : grid_[static_cast<size_t>(yy * gw + xx)]) {
          const cv::Point2f dd = q - p;
          if (dd.x * dd.x + dd.y * dd.y < min_d2) {
            ok = false;
            break;
          }
        }
      }
    }
    if (!ok) continue;
    const auto xn = camera_.pixelToNormalized(Eigen::Vector2d(p.x, p.y));
    if (!xn) continue;
    grid_[static_cast<size_t>(gy * gw + gx)].push_back(p);
    Track t;
    t.id = next_id_++;
    t.age = 1;
    t.px = p;
    t.xn = *xn;
    t.xn_prev = *xn;
    tracks_.push_back(t);
    ++added;
  }
  stats_.detected = added;
}

}  // namespace msvio
