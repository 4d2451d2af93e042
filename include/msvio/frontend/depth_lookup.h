#pragma once
/// @file Feature depths from a depth image registered to the feature's camera (thesis 7.3, Fig.
/// 7.7: "the aligned depth image serves as a lookup table for depth values of features at
/// arbitrary pixel locations").
///
/// The lookup is bilinear at the feature's (distorted) pixel position over the four surrounding
/// pixels, and only when all four are valid — finite, inside the depth stream's [min, max] range
/// (0 marks no return) — and agree: their spread (max − min) is at most edge_fraction of their
/// minimum. A feature next to a depth discontinuity (where interpolating would invent a depth
/// between the foreground and the background) or a hole gets no depth (NaN). Bilinear rather than
/// the nearest pixel: the features are sub-pixel, and over a slanted surface (a floor seen
/// obliquely) the nearest pixel's depth is off by up to half a pixel's depth gradient.

#include <opencv2/core/mat.hpp>
#include <string>

#include "msvio/core/params.h"
#include "msvio/core/status.h"
#include "msvio/frontend/feature_frame.h"

namespace msvio {

struct DepthLookupOptions {
  /// Relative spread of the four pixels above which the feature is on a discontinuity [-].
  double edge_fraction = 0.05;
  /// A depth frame belongs to its camera's image of the same stamp, or the nearest within this [s].
  double sync_tolerance_s = 0.005;

  template <class V>
  void visitFields(V& v) {
    v("edge_fraction", edge_fraction,
      "[-] relative depth spread of the 4 pixels above which a feature gets no depth",
      Constraint::positive());
    v("sync_tolerance_s", sync_tolerance_s,
      "[s] a depth frame belongs to its camera's image of the same stamp or the nearest within this",
      Constraint::nonNegative());
  }
};

/// What a lookup found.
struct DepthLookupStats {
  int with_depth = 0;  ///< features given a depth
  int no_return = 0;   ///< a pixel of the four invalid (0, NaN, out of range) or outside the image
  int edge = 0;        ///< on a discontinuity
};

/// Bilinear depth at pixel (u, v) of `depth` (CV_32FC1, metres) or NaN (see the file comment).
double lookupDepth(const cv::Mat& depth, double u, double v, double min_m, double max_m,
                   const DepthLookupOptions& o, DepthLookupStats* stats = nullptr);

/// Sets depth_m of every feature of `frame` from `depth`; an image that is not CV_32FC1 or whose
/// size is not width × height is an error (the features keep no depth). An all-invalid image is
/// no error (every feature gets NaN; the stats say why).
Status attachDepth(const cv::Mat& depth, int width, int height, double min_m, double max_m,
                   const DepthLookupOptions& o, FeatureFrame& frame, DepthLookupStats* stats = nullptr);

}  // namespace msvio
