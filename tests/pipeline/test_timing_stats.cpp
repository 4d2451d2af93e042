// Bounded run statistics (timing_stats.h): the median of any number of durations from a fixed
// histogram, within half a bin (0.5 %) of the exact upper median, independent of the order.
#include "msvio/pipeline/timing_stats.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

namespace msvio {
namespace {

double exactUpperMedian(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

TEST(MedianHistogram, EmptyAndTinyValuesGiveZero) {
  MedianHistogram h;
  EXPECT_EQ(h.count(), 0u);
  EXPECT_EQ(h.median(), 0.0);
  h.add(0.0);
  h.add(0.0);
  h.add(5e-4);  // below 1 µs
  EXPECT_EQ(h.count(), 3u);
  EXPECT_EQ(h.median(), 0.0);
  h.add(7.0);
  h.add(7.0);
  h.add(7.0);
  h.add(7.0);  // rank 3 of 7 is now a 7 ms value
  EXPECT_NEAR(h.median(), 7.0, 7.0 * 0.005);
}

TEST(MedianHistogram, WithinHalfABinOfTheExactMedian) {
  std::mt19937 rng(7);
  std::lognormal_distribution<double> ms(2.0, 1.5);  // ~0.1 ms .. ~1 s, like per-keyframe timings
  for (int n : {1, 2, 3, 10, 101, 1000, 20000}) {
    std::vector<double> v;
    MedianHistogram h;
    for (int i = 0; i < n; ++i) {
      v.push_back(ms(rng));
      h.add(v.back());
    }
    const double exact = exactUpperMedian(v);
    EXPECT_EQ(h.count(), static_cast<uint64_t>(n));
    EXPECT_NEAR(h.median(), exact, exact * 0.0051) << n << " values";
    // Deterministic and order-independent: the same values in another order, the same result.
    std::shuffle(v.begin(), v.end(), rng);
    MedianHistogram h2;
    for (double x : v) h2.add(x);
    EXPECT_EQ(h2.median(), h.median());
  }
}

TEST(MedianHistogram, ValuesBeyondTheRangeAreClamped) {
  MedianHistogram h;
  h.add(5e6);  // 5000 s: counted as 1000 s
  EXPECT_NEAR(h.median(), 1e6, 1e6 * 0.0051);
}

TEST(KeyframeTimingStats, OneValuePerFieldPerKeyframe) {
  KeyframeTimingStats s;
  for (int i = 1; i <= 5; ++i) {
    KeyframeTiming t;
    t.frontend_ms = i;
    t.optimize_ms = 10.0 * i;
    t.marginalize_ms = 0.0;
    t.total_ms = 100.0 * i;
    s.add(t);
  }
  EXPECT_EQ(s.total_ms.count(), 5u);
  EXPECT_NEAR(s.frontend_ms.median(), 3.0, 3.0 * 0.005);
  EXPECT_NEAR(s.optimize_ms.median(), 30.0, 30.0 * 0.005);
  EXPECT_EQ(s.marginalize_ms.median(), 0.0);
  EXPECT_NEAR(s.total_ms.median(), 300.0, 300.0 * 0.005);
}

}  // namespace
}  // namespace msvio
