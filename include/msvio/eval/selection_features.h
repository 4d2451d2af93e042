#pragma once
/// @file Selected versus ignored features per keyframe (msvio run --selection-features'
/// selection.csv, docs/formats.md), for the report's image-plane plots in the style of the
/// thesis' Figs. 6.7-6.8: each keyframe image's tracked features, red where the trail was in the
/// optimization, blue where it was tracked but ignored.

#include <string>
#include <vector>

#include "msvio/core/status.h"
#include "msvio/core/time.h"

namespace msvio::eval {

struct SelectionFeatures {
  struct Feature {
    int camera = 0;
    double u = 0.0, v = 0.0;  ///< pixel position [px]
    bool selected = false;
  };
  struct Keyframe {
    Timestamp t_ns = 0;  ///< IMU clock [ns]
    std::vector<Feature> features;
  };
  std::vector<Keyframe> keyframes;  ///< in time order
  int cameras = 0;                  ///< 1 + the largest camera index
  std::string path;                 ///< where it was read
};

/// Reads selection.csv (6 columns: t [ns], camera, id, u, v, selected 0/1; '#' lines skipped).
/// Errors name the file and line: a short row, a non-number, selected not 0/1, a negative camera,
/// a time before the previous row's, no rows.
Result<SelectionFeatures> readSelectionFeatures(const std::string& path);

}  // namespace msvio::eval
