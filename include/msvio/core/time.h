#pragma once
/// @file Time stamps: int64 nanoseconds at every interface (docs/conventions.md).

#include <cmath>
#include <cstdint>

namespace msvio {

/// Time stamp [ns]. The IMU clock is true time.
using Timestamp = int64_t;

constexpr int64_t kNsPerSec = 1'000'000'000;

/// Nanoseconds to seconds [s].
inline double toSec(Timestamp t_ns) { return static_cast<double>(t_ns) * 1e-9; }

/// Seconds to nanoseconds, rounded to the nearest nanosecond.
inline Timestamp fromSec(double t_s) { return static_cast<Timestamp>(std::llround(t_s * 1e9)); }

}  // namespace msvio
