// Front-end cost per 752x480 EuRoC frame with 150 features (target <= 3 ms on one core).
// OpenCV is pinned to one thread (cv::setNumThreads(1)) so the numbers are single-core.
// Counters of the tracker benchmarks: per-frame median (and mean) thread CPU time of
// FeatureTracker::process [ms], and per-frame medians of the stage split that the tracker
// measures with a wall clock (FrontendStats; inflated when the machine is shared). The stage
// benchmarks below time each OpenCV stage alone, in CPU time.
//
//   build-*/bin/bench_frontend --benchmark_repetitions=3 --benchmark_report_aggregates_only=true

#include <benchmark/benchmark.h>

#include <algorithm>
#include <ctime>
#include <filesystem>
#include <numeric>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <string>
#include <vector>

#include "msvio/frontend/clahe.h"
#include "msvio/frontend/feature_tracker.h"
#include "msvio/frontend/stereo_matcher.h"
#include "msvio/frontend/two_point_ransac.h"

namespace msvio {
namespace {

const char* kDir = "../shared/data/euroc_v101_static/mav0/cam0/data";

CameraCalibration cam0() {  // ../shared/data/euroc_v101_static/mav0/cam0/sensor.yaml
  CameraCalibration c;
  c.distortion = DistortionModel::kRadialTangential;
  c.distortion_coeffs = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
  return c;
}

const std::vector<cv::Mat>& staticFrames() {
  static const std::vector<cv::Mat> frames = [] {
    std::vector<std::string> files;
    std::vector<cv::Mat> out;
    for (const auto& dirs : {std::string(kDir), std::string("../") + kDir}) {
      if (!std::filesystem::is_directory(dirs)) continue;
      for (const auto& e : std::filesystem::directory_iterator(dirs)) files.push_back(e.path().string());
      break;
    }
    std::sort(files.begin(), files.end());
    for (const auto& f : files) out.push_back(cv::imread(f, cv::IMREAD_GRAYSCALE));
    return out;
  }();
  return frames;
}

/// A camera panning over the first real image: translation of (2.5, 1.0) px per frame plus a
/// slow in-plane rotation, so features leave the view and detection runs most frames.
const std::vector<cv::Mat>& movingFrames() {
  static const std::vector<cv::Mat> frames = [] {
    std::vector<cv::Mat> out;
    if (staticFrames().empty()) return out;
    const cv::Mat& src = staticFrames().front();
    for (int k = 0; k < 60; ++k) {
      cv::Mat M = cv::getRotationMatrix2D(cv::Point2f(376.f, 240.f), 0.05 * k, 1.0);
      M.at<double>(0, 2) += 2.5 * k - 75.0;
      M.at<double>(1, 2) += 1.0 * k - 30.0;
      cv::Mat dst;
      cv::warpAffine(src, dst, M, src.size(), cv::INTER_LINEAR, cv::BORDER_REFLECT_101);
      out.push_back(dst);
    }
    return out;
  }();
  return frames;
}

double threadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

void runTracker(benchmark::State& state, const std::vector<cv::Mat>& frames, bool pingpong,
                const FrontendOptions& options = FrontendOptions()) {
  cv::setNumThreads(1);
  if (frames.empty()) {
    state.SkipWithError("EuRoC static images not found (run from the repository root)");
    return;
  }
  const auto cam = Camera::create(cam0());
  auto tracker = FeatureTracker::create(options, *cam, 0);
  std::vector<double> clahe, pyr, klt, ransac, det, total, feats, cpu;
  int detect_frames = 0;
  Timestamp t = 0;
  size_t k = 0;
  int dir = 1;
  for (auto _ : state) {
    t += 50'000'000;
    const double c0 = threadCpuMs();
    auto f = tracker->process(t, frames[k]);
    cpu.push_back(threadCpuMs() - c0);
    benchmark::DoNotOptimize(f);
    const FrontendStats& s = tracker->lastStats();
    clahe.push_back(s.ms_clahe);
    pyr.push_back(s.ms_pyramid);
    klt.push_back(s.ms_klt);
    ransac.push_back(s.ms_ransac);
    det.push_back(s.ms_detect);
    total.push_back(s.ms_total);
    feats.push_back(s.features_out);
    detect_frames += s.detected > 0 ? 1 : 0;
    // Static: cycle. Moving: play forwards and backwards so the motion never jumps.
    if (pingpong) {
      if (k + 1 == frames.size()) dir = -1;
      if (k == 0) dir = 1;
      k = static_cast<size_t>(static_cast<int>(k) + dir);
    } else {
      k = (k + 1) % frames.size();
    }
  }
  state.counters["clahe_ms"] = median(clahe);
  state.counters["pyramid_ms"] = median(pyr);
  state.counters["klt_ms"] = median(klt);
  state.counters["ransac_ms"] = median(ransac);
  state.counters["detect_ms"] = median(det);
  state.counters["total_ms"] = median(total);
  state.counters["features"] = median(feats);
  state.counters["cpu_median_ms"] = median(cpu);
  state.counters["cpu_mean_ms"] = std::accumulate(cpu.begin(), cpu.end(), 0.0) / static_cast<double>(cpu.size());
  state.counters["detect_frac"] = static_cast<double>(detect_frames) / static_cast<double>(cpu.size());
}

void BM_FrontendStaticEuroc(benchmark::State& state) { runTracker(state, staticFrames(), false); }
BENCHMARK(BM_FrontendStaticEuroc)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_FrontendMovingWarp(benchmark::State& state) { runTracker(state, movingFrames(), true); }
BENCHMARK(BM_FrontendMovingWarp)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_FrontendMovingWarpDetectEveryFrame(benchmark::State& state) {
  // The thesis' literal top-up: detection whenever a single feature is missing.
  FrontendOptions o;
  o.detector.min_new_features = 1;
  runTracker(state, movingFrames(), true, o);
}
BENCHMARK(BM_FrontendMovingWarpDetectEveryFrame)->Unit(benchmark::kMillisecond)->MinTime(2.0);

/// Pre-equalized frames and 150 corners of the first one, for the stage benchmarks.
struct StageData {
  cv::Mat eq0, eq1;
  std::vector<cv::Point2f> pts;
};
const StageData& stageData() {
  static const StageData d = [] {
    StageData s;
    if (movingFrames().size() < 2) return s;
    auto clahe = cv::createCLAHE(3.0, cv::Size(8, 8));
    clahe->apply(movingFrames()[0], s.eq0);
    clahe->apply(movingFrames()[1], s.eq1);
    cv::goodFeaturesToTrack(s.eq0, s.pts, 150, 0.01, 20.0);
    return s;
  }();
  return d;
}

void BM_Pyramid(benchmark::State& state) {
  cv::setNumThreads(1);
  if (stageData().eq0.empty()) return state.SkipWithError("no images");
  std::vector<cv::Mat> pyr;
  for (auto _ : state) cv::buildOpticalFlowPyramid(stageData().eq0, pyr, cv::Size(15, 15), 3, true);
}
BENCHMARK(BM_Pyramid)->Unit(benchmark::kMicrosecond);

void BM_Lk150ForwardBackward(benchmark::State& state) {
  // The default LK of the tracker: 15x15, 3 levels forward; level-0 backward from the start.
  cv::setNumThreads(1);
  const StageData& d = stageData();
  if (d.eq0.empty()) return state.SkipWithError("no images");
  std::vector<cv::Mat> p0, p1;
  cv::buildOpticalFlowPyramid(d.eq0, p0, cv::Size(15, 15), 3, true);
  cv::buildOpticalFlowPyramid(d.eq1, p1, cv::Size(15, 15), 3, true);
  std::vector<cv::Point2f> fwd, back;
  std::vector<uchar> st;
  std::vector<float> err;
  const cv::TermCriteria term(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
  for (auto _ : state) {
    cv::calcOpticalFlowPyrLK(p0, p1, d.pts, fwd, st, err, cv::Size(15, 15), 3, term, 0, 1e-4);
    back = d.pts;
    cv::calcOpticalFlowPyrLK(p1, p0, fwd, back, st, err, cv::Size(15, 15), 0, term, cv::OPTFLOW_USE_INITIAL_FLOW,
                             1e-4);
  }
}
BENCHMARK(BM_Lk150ForwardBackward)->Unit(benchmark::kMicrosecond);

void BM_EssentialRansac150(benchmark::State& state) {
  // 150 tracked points of the moving sequence, normalized with the pinhole part of cam0.
  cv::setNumThreads(1);
  const StageData& d = stageData();
  if (d.eq0.empty()) return state.SkipWithError("no images");
  std::vector<cv::Mat> p0, p1;
  cv::buildOpticalFlowPyramid(d.eq0, p0, cv::Size(15, 15), 3, true);
  cv::buildOpticalFlowPyramid(d.eq1, p1, cv::Size(15, 15), 3, true);
  std::vector<cv::Point2f> fwd;
  std::vector<uchar> st;
  std::vector<float> err;
  cv::calcOpticalFlowPyrLK(p0, p1, d.pts, fwd, st, err, cv::Size(15, 15), 3);
  const CameraCalibration c = cam0();
  std::vector<cv::Point2d> a, b;
  for (size_t i = 0; i < fwd.size(); ++i) {
    a.emplace_back((d.pts[i].x - c.cx) / c.fx, (d.pts[i].y - c.cy) / c.fy);
    b.emplace_back((fwd[i].x - c.cx) / c.fx, (fwd[i].y - c.cy) / c.fy);
  }
  cv::Mat mask;
  for (auto _ : state) {
    cv::setRNGSeed(1);
    benchmark::DoNotOptimize(
        cv::findEssentialMat(a, b, cv::Mat::eye(3, 3, CV_64F), cv::RANSAC, 0.999, 1.0 / 458.0, 500, mask));
  }
}
BENCHMARK(BM_EssentialRansac150)->Unit(benchmark::kMicrosecond);

void BM_Clahe(benchmark::State& state) {
  cv::setNumThreads(1);
  if (staticFrames().empty()) return state.SkipWithError("no images");
  auto clahe = cv::createCLAHE(3.0, cv::Size(8, 8));
  cv::Mat out;
  for (auto _ : state) clahe->apply(staticFrames()[0], out);
}
BENCHMARK(BM_Clahe)->Unit(benchmark::kMicrosecond);

void BM_MsvioClahe(benchmark::State& state) {  // what the tracker uses: same pixels as BM_Clahe
  if (staticFrames().empty()) return state.SkipWithError("no images");
  Clahe clahe(3.0, 8);
  cv::Mat out;
  for (auto _ : state) clahe.apply(staticFrames()[0], out);
}
BENCHMARK(BM_MsvioClahe)->Unit(benchmark::kMicrosecond);

void BM_ShiTomasiResponse(benchmark::State& state) {
  if (staticFrames().empty()) return state.SkipWithError("no images");
  cv::Mat out;
  std::vector<int32_t> scratch;
  for (auto _ : state) shiTomasiResponse(staticFrames()[0], 3, out, scratch);
}
BENCHMARK(BM_ShiTomasiResponse)->Unit(benchmark::kMicrosecond);

void BM_CvCornerMinEigenVal(benchmark::State& state) {  // the library call it replaces
  cv::setNumThreads(1);
  if (staticFrames().empty()) return state.SkipWithError("no images");
  cv::Mat out;
  for (auto _ : state) cv::cornerMinEigenVal(staticFrames()[0], out, 3, 3);
}
BENCHMARK(BM_CvCornerMinEigenVal)->Unit(benchmark::kMicrosecond);

void BM_TwoPointRansac150(benchmark::State& state) {
  // 150 correspondences of a translating camera, 10 % outliers.
  std::vector<Eigen::Vector2d> a, b;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.02, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(0.05, 0.01, 0.02);
  uint32_t s = 1;
  auto uni = [&s] { s = s * 1664525u + 1013904223u; return (s >> 8) * (1.0 / 16777216.0); };
  for (int i = 0; i < 150; ++i) {
    const Eigen::Vector3d P(uni() * 4 - 2, uni() * 3 - 1.5, 2 + uni() * 6);
    const Eigen::Vector3d P1 = R.transpose() * (P - t);
    a.emplace_back(P.x() / P.z(), P.y() / P.z());
    Eigen::Vector2d q(P1.x() / P1.z(), P1.y() / P1.z());
    if (i % 10 == 0) q += Eigen::Vector2d(0.02, -0.015);
    b.push_back(q);
  }
  TwoPointRansacOptions o;
  for (auto _ : state) benchmark::DoNotOptimize(twoPointRansac(a, b, R, o));
}
BENCHMARK(BM_TwoPointRansac150)->Unit(benchmark::kMicrosecond);

/// Stereo left->right matching (StereoMatcher, 5.1.1) on the first real cam0/cam1 pair of the
/// static clip: 150 Shi-Tomasi corners of CLAHE'd cam0 matched into CLAHE'd cam1 with the EuRoC
/// calibration (sensor.yaml of each camera): two pyramids, LK forward and backward, the epipolar
/// and depth checks. Counter: matches.
void BM_StereoMatchEuroc(benchmark::State& state) {
  cv::setNumThreads(1);
  const std::string dir = std::filesystem::is_directory(kDir) ? std::string(kDir) : std::string("../") + kDir;
  const std::string dir1 = dir.substr(0, dir.size() - std::string("cam0/data").size()) + "cam1/data";
  if (staticFrames().empty() || !std::filesystem::is_directory(dir1)) return state.SkipWithError("no images");
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(dir1)) files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  const cv::Mat right_raw = cv::imread(files.front(), cv::IMREAD_GRAYSCALE);
  auto clahe = cv::createCLAHE(3.0, cv::Size(8, 8));
  cv::Mat left, right;
  clahe->apply(staticFrames().front(), left);
  clahe->apply(right_raw, right);
  CameraCalibration l = cam0(), r = cam0();
  r.fx = 457.587;
  r.fy = 456.134;
  r.cx = 379.999;
  r.cy = 255.238;
  r.distortion_coeffs = {-0.28368365, 0.07451284, -0.00010473, -3.55590700e-05};
  Eigen::Matrix4d T0, T1;  // T_BS of cam0 and cam1
  T0 << 0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975, 0.999557249008, 0.0149672133247,
      0.025715529948, -0.064676986768, -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949,
      0, 0, 0, 1;
  T1 << 0.0125552670891, -0.999755099723, 0.0182237714554, -0.0198435579556, 0.999598781151, 0.0130119051815,
      0.0251588363115, 0.0453689425024, -0.0253898008918, 0.0179005838253, 0.999517347078, 0.00786212447038,
      0, 0, 0, 1;
  l.T_bc = Pose::fromMatrix(T0);
  r.T_bc = Pose::fromMatrix(T1);
  auto cam = Camera::create(l);
  StereoMatcherOptions opts;  // the defaults, or the window and fb threshold [0.1 px] of the arguments
  if (state.range(0) > 0) opts.window_px = static_cast<int>(state.range(0));
  if (state.range(1) > 0) opts.max_fb_error_px = 0.1 * static_cast<double>(state.range(1));
  auto matcher = StereoMatcher::create(opts, l, r);
  if (!cam.ok() || !matcher.ok()) return state.SkipWithError("calibration");
  std::vector<cv::Point2f> corners;
  cv::goodFeaturesToTrack(left, corners, 150, 0.01, 20.0);
  FeatureFrame f;
  for (const auto& c : corners) {
    FeatureObservation o;
    o.id = static_cast<int64_t>(f.features.size());
    o.px = Eigen::Vector2d(c.x, c.y);
    const auto xn = cam->pixelToNormalized(o.px);
    if (!xn) continue;
    o.xn = *xn;
    f.features.push_back(o);
  }
  int matched = 0;
  for (auto _ : state) {
    auto m = matcher->match(f, left, right, 1);
    matched = m.ok() ? static_cast<int>(m->features.size()) : -1;
    benchmark::DoNotOptimize(matched);
  }
  state.counters["features"] = static_cast<double>(f.features.size());
  state.counters["matches"] = matched;
  const StereoMatchStats& st = matcher->lastStats();
  state.counters["lost"] = st.lost_klt;
  state.counters["fb"] = st.rejected_fb;
  state.counters["epipolar"] = st.rejected_epipolar;
  state.counters["depth"] = st.rejected_depth;
  state.counters["outside"] = static_cast<double>(f.features.size()) - st.candidates;
}
// Arguments: window side [px] and forward-backward threshold [0.1 px], 0 = the default (15 px, 0.5 px).
BENCHMARK(BM_StereoMatchEuroc)->Unit(benchmark::kMillisecond)->Args({0, 0})->Args({21, 0})->Args({0, 10});

}  // namespace
}  // namespace msvio
