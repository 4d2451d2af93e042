#pragma once
/// @file The downward rangefinder's readings (docs/sim.md, "Depth camera and rangefinder"): a ray
/// cast from the sensor along its +z into the scene — so boxes on the floor (scene.extra_boxes,
/// clutter) are an uneven floor the range sees — with Gaussian noise, no return (0) beyond
/// max_range, and optionally drop-out bursts and spurious short returns (RangeSpec).

#include <cstdint>
#include <vector>

#include "msvio/core/measurements.h"
#include "msvio/core/pose.h"
#include "msvio/sim/scenario.h"
#include "msvio/sim/scene.h"
#include "msvio/sim/trajectory.h"

namespace msvio::sim {

/// Sensor z along body −z (pointing down), x along body x: R_br of the simulated rangefinder.
Eigen::Matrix3d rangefinderRotation();

/// What happened to one reading.
enum class RangeEvent { kNominal, kNoReturn, kDropout, kOutlier };

/// Readings at t_k = k / rate_hz for t_k <= duration (t on the trajectory's clock, from 0; the
/// caller adds its origin). The noise draws are those of a spec without drop-outs and outliers
/// (separate random streams), so turning them on changes only the readings they hit. `events`
/// (optional): what each reading is.
std::vector<RangeSample> simulateRange(const Scene& scene, const SimTrajectory& traj, const RangeSpec& spec,
                                       Timestamp duration_ns, uint64_t seed, std::vector<RangeEvent>* events = nullptr);

}  // namespace msvio::sim
