#pragma once
/// @file Run statistics in bounded memory: a run of any length reports the medians of its
/// per-keyframe and per-image timings without keeping one value per keyframe (issue 11, "RSS
/// flat": the rows themselves are streamed to timing.csv as they are produced).

#include <cstdint>
#include <vector>

#include "msvio/pipeline/estimator.h"

namespace msvio {

/// The median of a stream of non-negative durations [ms] from a fixed histogram: ~16 KB however
/// many values, deterministic (same values → same result, in any order). The bins are 1 % wide
/// (log-spaced) from 1 µs to 1000 s; values below 1 µs count as 0, values above 1000 s as 1000 s.
/// Timings are reported only, never used in a decision, so the bin width is the only error.
class MedianHistogram {
 public:
  MedianHistogram();
  void add(double ms);
  std::uint64_t count() const { return count_; }
  /// The value of rank ⌊n/2⌋ (0-based; the upper median, as std::nth_element at n/2 picks it)
  /// to within half a bin (±0.5 %): the geometric centre of its bin; 0 if it is below 1 µs or
  /// nothing was added.
  double median() const;

 private:
  std::vector<std::uint64_t> bins_;  // [0]: below 1 µs; [i ≥ 1]: [lo·r^(i-1), lo·r^i)
  std::uint64_t count_ = 0;
};

/// The medians of KeyframeTiming's durations over a run (summary.json, `msvio run`'s summary).
struct KeyframeTimingStats {
  MedianHistogram frontend_ms, optimize_ms, marginalize_ms, total_ms;
  MedianHistogram stereo_ms;  ///< keyframes with stereo matching only
  void add(const KeyframeTiming& t) {
    if (t.stereo_ms > 0.0) stereo_ms.add(t.stereo_ms);
    frontend_ms.add(t.frontend_ms);
    optimize_ms.add(t.optimize_ms);
    marginalize_ms.add(t.marginalize_ms);
    total_ms.add(t.total_ms);
  }
};

}  // namespace msvio
