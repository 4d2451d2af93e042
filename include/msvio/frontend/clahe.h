#pragma once
/// @file Contrast-limited adaptive histogram equalization of 8-bit grey images (thesis 3.1.4),
/// computing exactly what cv::CLAHE (OpenCV 4.x, CPU path) computes, in less time: the
/// per-pixel interpolation is written per tile column (no per-pixel index loads) on float
/// look-up tables, and every buffer is kept between calls. docs/frontend.md explains the
/// arithmetic that makes the two identical.

#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace msvio {

class Clahe {
 public:
  /// `clip_limit` [-]: histogram clip limit relative to the mean bin count (cv::CLAHE's
  /// clipLimit; <= 0: no clipping); `tiles` [tiles]: tiles per image side (>= 1).
  Clahe(double clip_limit, int tiles);

  /// dst = CLAHE(src), src CV_8UC1. dst is (re)allocated only when the size changes; src and
  /// dst must not share pixels. An image whose sides are not multiples of the tile grid goes to
  /// cv::CLAHE (which pads it), with the same result as before.
  void apply(const cv::Mat& src, cv::Mat& dst);

 private:
  void prepareColumns(int width, int height);
  void computeLuts(const cv::Mat& src);

  double clip_limit_;
  int tiles_;
  cv::Ptr<cv::CLAHE> fallback_;  ///< sizes that are not multiples of the grid (created on use)
  int width_ = -1, height_ = -1;
  int tile_w_ = 0, tile_h_ = 0;
  std::vector<float> lut_;  ///< tiles² × 256 mapped values (integers 0..255 stored as float)
  /// Runs of columns that interpolate between the same two tile columns.
  struct ColumnRun {
    int x_begin, x_end;  ///< [x_begin, x_end)
    int tile_lo, tile_hi;
  };
  std::vector<ColumnRun> runs_;
  std::vector<float> xa_, xa1_;  ///< horizontal interpolation weights per column
};

}  // namespace msvio
