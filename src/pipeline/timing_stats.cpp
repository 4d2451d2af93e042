#include "msvio/pipeline/timing_stats.h"

#include <algorithm>
#include <cmath>

namespace msvio {

namespace {

constexpr double kLowestMs = 1e-3;   // 1 µs
constexpr double kHighestMs = 1e6;   // 1000 s
constexpr double kBinRatio = 1.01;   // 1 % per bin

int binCount() { return 2 + static_cast<int>(std::ceil(std::log(kHighestMs / kLowestMs) / std::log(kBinRatio))); }

}  // namespace

MedianHistogram::MedianHistogram() : bins_(static_cast<size_t>(binCount()), 0) {}

void MedianHistogram::add(double ms) {
  size_t i = 0;
  if (ms >= kLowestMs) {  // false for NaN too: it counts as 0 rather than being lost
    const double k = std::floor(std::log(std::min(ms, kHighestMs) / kLowestMs) / std::log(kBinRatio));
    i = std::min(bins_.size() - 1, 1 + static_cast<size_t>(k));
  }
  ++bins_[i];
  ++count_;
}

double MedianHistogram::median() const {
  if (count_ == 0) return 0.0;
  const std::uint64_t rank = count_ / 2;
  std::uint64_t below = 0;
  for (size_t i = 0; i < bins_.size(); ++i) {
    below += bins_[i];
    if (below > rank) {
      if (i == 0) return 0.0;
      return std::min(kHighestMs, kLowestMs * std::pow(kBinRatio, static_cast<double>(i) - 0.5));
    }
  }
  return kHighestMs;  // not reached: the bins hold count_ values
}

}  // namespace msvio
