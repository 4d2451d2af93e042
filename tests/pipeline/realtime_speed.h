#pragma once
// Playback speed of the real-time tests. MSVIO_TEST_REALTIME_SPEED (a factor, default 1) scales
// the nominal speed: scripts/sanitize.sh sets it below 1 because instrumented code runs 2-15x
// slower, and a real-time test played at full speed there measures the sanitizer's cost (dropped
// keyframes), not msvio's threads.
#include <cstdlib>
#include <string>

namespace msvio::test {

inline double realtimeTestSpeed(double nominal) {
  const char* s = std::getenv("MSVIO_TEST_REALTIME_SPEED");
  if (s == nullptr || *s == '\0') return nominal;
  char* end = nullptr;
  const double factor = std::strtod(s, &end);
  return (end != s && *end == '\0' && factor > 0.0) ? nominal * factor : nominal;
}

}  // namespace msvio::test
