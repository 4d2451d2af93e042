#include "msvio/selection/baselines.h"

#include <algorithm>
#include <limits>

namespace msvio::selection {

size_t uniformIndex(std::mt19937_64& rng, size_t n) {
  // Lemire's multiply-shift on the top 32 bits would be faster; 53-bit scaling is exact enough for
  // candidate counts and, unlike std::uniform_int_distribution, specified by the code itself.
  const double u = static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);  // [0, 1)
  return std::min(n - 1, static_cast<size_t>(u * static_cast<double>(n)));
}

std::vector<size_t> evenSplitSelect(const std::vector<int>& cam_of,
                                    const std::vector<Eigen::Vector3d>& bearing,
                                    const std::vector<char>& kept, int count, std::mt19937_64& rng) {
  int num_cams = 0;
  for (const int c : cam_of) num_cams = std::max(num_cams, c + 1);
  std::vector<std::vector<size_t>> free(static_cast<size_t>(num_cams)), chosen(static_cast<size_t>(num_cams));
  for (size_t i = 0; i < cam_of.size(); ++i)
    (kept[i] ? chosen : free)[static_cast<size_t>(cam_of[i])].push_back(i);
  // Per-camera budget (5.3.3): one slot at a time to the camera with the fewest trails (kept + new)
  // that still has candidates, ties to the lower camera — an even split whose unused share
  // goes to the other cameras (6.3).
  std::vector<int> quota(static_cast<size_t>(num_cams), 0);
  for (int slot = 0; slot < count; ++slot) {
    int best = -1;
    for (int c = 0; c < num_cams; ++c) {
      const size_t cu = static_cast<size_t>(c);
      if (quota[cu] >= static_cast<int>(free[cu].size())) continue;
      if (best < 0 || chosen[cu].size() + static_cast<size_t>(quota[cu]) <
                          chosen[static_cast<size_t>(best)].size() +
                              static_cast<size_t>(quota[static_cast<size_t>(best)])) {
        best = c;
      }
    }
    if (best < 0) break;
    ++quota[static_cast<size_t>(best)];
  }
  std::vector<size_t> out;
  for (int c = 0; c < num_cams; ++c) {
    const size_t cu = static_cast<size_t>(c);
    std::vector<size_t>& pool = free[cu];
    std::vector<Eigen::Vector3d> picked;
    for (const size_t i : chosen[cu]) picked.push_back(bearing[i]);
    // max_dot[j]: cosine of the smallest angle between pool[j] and the picked bearings.
    std::vector<double> max_dot(pool.size(), -std::numeric_limits<double>::infinity());
    auto absorb = [&](const Eigen::Vector3d& b) {
      for (size_t j = 0; j < pool.size(); ++j) max_dot[j] = std::max(max_dot[j], bearing[pool[j]].dot(b));
    };
    for (const Eigen::Vector3d& b : picked) absorb(b);
    std::vector<char> used(pool.size(), 0);
    for (int q = 0; q < quota[cu]; ++q) {
      size_t j_best = pool.size();
      if (picked.empty()) {
        j_best = uniformIndex(rng, pool.size());  // the random start
      } else {
        for (size_t j = 0; j < pool.size(); ++j) {  // farthest point: largest smallest angle
          if (!used[j] && (j_best == pool.size() || max_dot[j] < max_dot[j_best])) j_best = j;
        }
      }
      used[j_best] = 1;
      out.push_back(pool[j_best]);
      picked.push_back(bearing[pool[j_best]]);
      absorb(picked.back());
    }
  }
  return out;
}

std::vector<size_t> randomSelect(const std::vector<char>& kept, int count, std::mt19937_64& rng) {
  std::vector<size_t> pool;
  for (size_t i = 0; i < kept.size(); ++i) {
    if (!kept[i]) pool.push_back(i);
  }
  const size_t picks = std::min(pool.size(), static_cast<size_t>(std::max(count, 0)));
  for (size_t i = 0; i < picks; ++i) std::swap(pool[i], pool[i + uniformIndex(rng, pool.size() - i)]);
  pool.resize(picks);
  return pool;
}

}  // namespace msvio::selection
