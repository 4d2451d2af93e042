#pragma once
/// @file The msvio application configuration: one Options section per module, loaded from
/// YAML by io/config.h (defaults overlaid by the user's file) and printed by
/// `msvio config --dump`. config/default.yaml is the dump of the defaults. Part of the library
/// (not of apps/) so that tests and other programs load configuration files exactly as `msvio`
/// does.
///
/// Adding a module's options is one line in visitFields (plus its member):
///   v.section("imu", imu, "IMU preintegration");

#include <string>

#include "msvio/core/params.h"
#include "msvio/core/status.h"
#include "msvio/io/dataset.h"
#include "msvio/pipeline/estimator.h"

namespace msvio {

struct AppConfig {
  DatasetOptions dataset;
  EstimatorOptions estimator;

  template <class V>
  void visitFields(V& v) {
    v.section("dataset", dataset, "dataset readers: EuRoC/ASL, TUM-VI, TUM RGB-D (docs/formats.md)");
    v.section("estimator", estimator, "the visual-inertial estimator (docs/backend.md, docs/frontend.md)");
  }
};

/// Overlays the YAML file `path` on `config` (io/config.h loadOptionsFile: unknown keys, types,
/// constraints and cross-field checks are errors naming file, line and key).
Status loadAppConfig(const std::string& path, AppConfig& config);

/// The effective configuration as commented YAML (io/config.h dumpOptions).
std::string dumpAppConfig(const AppConfig& config);

}  // namespace msvio
