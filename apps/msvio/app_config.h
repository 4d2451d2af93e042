#pragma once
/// @file The msvio application configuration: one Options section per module, loaded from
/// YAML by io/config.h (defaults overlaid by the user's file) and printed by
/// `msvio config --dump`. config/default.yaml is the dump of the defaults.
///
/// Adding a module's options is one line in visitFields (plus its member):
///   v.section("imu", imu, "IMU preintegration");

#include "msvio/core/params.h"
#include "msvio/io/dataset.h"
#include "msvio/pipeline/estimator.h"

namespace msvio::cli {

struct AppConfig {
  DatasetOptions dataset;
  EstimatorOptions estimator;

  template <class V>
  void visitFields(V& v) {
    v.section("dataset", dataset, "dataset readers: EuRoC/ASL, TUM-VI, TUM RGB-D (docs/formats.md)");
    v.section("estimator", estimator, "the visual-inertial estimator (docs/backend.md, docs/frontend.md)");
  }
};

}  // namespace msvio::cli
