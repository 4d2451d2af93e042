#pragma once
/// @file The baseline selections the information gain is compared with (thesis 5.3.3, 6.3).
///
/// Both choose `count` new trails among the candidates not already kept (`kept`, the set H of 6.1),
/// deterministically for a given generator state.
///  - Even split (5.3.3, as run in 6.3): the budget is split evenly across the cameras; a camera
///    with too few candidates gives its unused share to the others (water filling on each camera's
///    total, kept trails included). Inside a camera the trails are "chosen randomly in a way that
///    maximizes the minimum angular distance between neighboring feature bearing vectors" (6.3):
///    a random first trail (unless the camera already keeps some), then farthest-point picks —
///    each time the candidate whose smallest angle to the camera's chosen bearings is largest.
///  - Random: uniform without replacement (partial Fisher-Yates).

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

namespace msvio::selection {

/// Uniform integer in [0, n) from a 64-bit generator (the same on every platform; n > 0).
size_t uniformIndex(std::mt19937_64& rng, size_t n);

/// Even split with max-min-angle choice inside each camera. cam_of[i] ≥ 0: candidate i's camera;
/// bearing[i]: its unit bearing in that camera (e.g. at the newest keyframe); kept[i]: already in
/// H. Returns the new picks (not kept), at most `count`, camera by camera.
std::vector<size_t> evenSplitSelect(const std::vector<int>& cam_of,
                                    const std::vector<Eigen::Vector3d>& bearing,
                                    const std::vector<char>& kept, int count, std::mt19937_64& rng);

/// `count` candidates not kept, uniformly at random.
std::vector<size_t> randomSelect(const std::vector<char>& kept, int count, std::mt19937_64& rng);

}  // namespace msvio::selection
