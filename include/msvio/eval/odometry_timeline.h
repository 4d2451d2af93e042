#pragma once
/// @file The final odometry stream's source and state over time (msvio run's odometry.csv,
/// docs/formats.md), for the report's source / state plot (thesis 4.4: Fig. 4.7's states and the
/// source switches of 4.4.2).

#include <string>
#include <vector>

#include "msvio/core/status.h"
#include "msvio/core/time.h"

namespace msvio::eval {

struct OdometryTimeline {
  std::vector<Timestamp> t_ns;      ///< row times (IMU clock) [ns]
  std::vector<std::string> source;  ///< per row: "aux", "primary"
  std::vector<std::string> state;   ///< per row: "rest", "non-ideal", "nominal", "pre-rest", "pre-nonideal"
  /// Rows whose source differs from the previous row's: the switch instants.
  struct Switch {
    Timestamp t_ns = 0;
    std::string from, to;
  };
  std::vector<Switch> switches;
  std::string path;  ///< where it was read
};

/// The sources and states the final stream can be in, in the plot's order (bottom up).
const std::vector<std::string>& odometrySourceNames();
const std::vector<std::string>& odometryStateNames();

/// Reads odometry.csv (14 columns; source and state the 12th and 13th). Errors name the file and
/// line: a short row, an unknown source or state, a time not after the previous row's.
Result<OdometryTimeline> readOdometryTimeline(const std::string& path);

}  // namespace msvio::eval
