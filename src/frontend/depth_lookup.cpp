// Feature depths from a registered depth image (frontend/depth_lookup.h, thesis 7.3).
#include "msvio/frontend/depth_lookup.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace msvio {

double lookupDepth(const cv::Mat& depth, double u, double v, double min_m, double max_m,
                   const DepthLookupOptions& o, DepthLookupStats* stats) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  if (!(std::isfinite(u) && std::isfinite(v))) {
    if (stats) ++stats->no_return;
    return kNaN;
  }
  const double fu = std::floor(u), fv = std::floor(v);
  const int x0 = static_cast<int>(fu), y0 = static_cast<int>(fv);
  if (x0 < 0 || y0 < 0 || x0 + 1 >= depth.cols || y0 + 1 >= depth.rows) {
    if (stats) ++stats->no_return;
    return kNaN;
  }
  double d[4];
  d[0] = depth.at<float>(y0, x0);
  d[1] = depth.at<float>(y0, x0 + 1);
  d[2] = depth.at<float>(y0 + 1, x0);
  d[3] = depth.at<float>(y0 + 1, x0 + 1);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double z : d) {
    if (!std::isfinite(z) || !(z >= min_m && z <= max_m) || !(z > 0.0)) {
      if (stats) ++stats->no_return;
      return kNaN;
    }
    lo = std::min(lo, z);
    hi = std::max(hi, z);
  }
  if (hi - lo > o.edge_fraction * lo) {
    if (stats) ++stats->edge;
    return kNaN;
  }
  const double a = u - fu, b = v - fv;
  if (stats) ++stats->with_depth;
  return (1 - b) * ((1 - a) * d[0] + a * d[1]) + b * ((1 - a) * d[2] + a * d[3]);
}

Status attachDepth(const cv::Mat& depth, int width, int height, double min_m, double max_m,
                   const DepthLookupOptions& o, FeatureFrame& frame, DepthLookupStats* stats) {
  for (auto& f : frame.features) f.depth_m = std::numeric_limits<double>::quiet_NaN();
  if (depth.empty() || depth.type() != CV_32FC1) {
    return Status::Errorf(
        "depth image of camera {} at {} ns: {} (expected 32-bit float metres): no feature depths",
        frame.cam_id, frame.t_ns, depth.empty() ? "empty" : "wrong pixel type");
  }
  if (depth.cols != width || depth.rows != height) {
    return Status::Errorf(
        "depth image of camera {} at {} ns is {}x{} but the camera's images are {}x{}: no "
        "feature depths",
        frame.cam_id, frame.t_ns, depth.cols, depth.rows, width, height);
  }
  for (auto& f : frame.features) f.depth_m = lookupDepth(depth, f.px.x(), f.px.y(), min_m, max_m, o, stats);
  return Status::Ok();
}

}  // namespace msvio
