#pragma once
// Test check shared by the position- and pose-state selection tests: lazy greedy (submodular
// bound) against Alg. 1 and against the rank-k form of the same trail information.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "msvio/selection/information_gain.h"
#include "msvio/selection/logdet_greedy.h"
#include "selection/scene.h"

namespace msvio::test {

/// Candidates of the thesis' 6.3 hallway seen now by the forward or the downward camera (at most
/// `per_camera` each), over a 10-keyframe future 0.2 m apart at height z; `turning` gives the
/// future a slow yaw and pitch so the attitudes differ (for pose states, `io.pose`).
inline std::vector<selection::TrailInformation> hallwayTrailCandidates(double z, int per_camera,
                                                                       const selection::InformationOptions& io,
                                                                       bool turning) {
  using namespace selection;
  std::mt19937 rng(9);
  const std::vector<Eigen::Vector3d> landmarks = hallwayFeatures(rng, 12.0, 3.0);
  const std::vector<PredictionCamera> cams = forwardAndDownCameras();
  std::vector<Pose> future = hallwayPoses(10, 0.0, 0.2, z);
  if (turning) {
    for (size_t k = 0; k < future.size(); ++k) {
      future[k].q = expQuat(Eigen::Vector3d(0.0, 0.02 * static_cast<double>(k), 0.05 * static_cast<double>(k)));
    }
  }
  const Pose now(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, z));
  std::vector<TrailInformation> out;
  for (size_t c = 0; c < cams.size(); ++c) {
    int taken = 0;
    for (const Eigen::Vector3d& l : landmarks) {
      Eigen::Matrix<double, 2, 3> F;
      if (taken == per_camera || !predictObservation(now, cams[c], l, {}, &F)) continue;
      out.push_back(trailInformation(future, cams[c], l, io));
      ++taken;
    }
  }
  return out;
}

/// With 10 exact ties appended to `candidates`, and with and without H (every 9th candidate added
/// to `empty` first): lazy greedy picks what Alg. 1 picks, with the same gains and f(G), in fewer
/// than 1/`evaluation_divisor` of its gain evaluations; the rank-k form of the same Λ (the
/// structured blocks F, Fr cleared) picks the same with f(G) within 1e-9.
inline void expectLazyGreedyEqualsGreedy(std::vector<selection::TrailInformation> candidates,
                                         const selection::LogdetObjective& empty, int picks, int evaluation_divisor,
                                         const std::string& label) {
  using namespace selection;
  for (size_t i = 0; i < 10; ++i) candidates.push_back(candidates[3 * i]);  // exact ties
  const std::vector<double> p(candidates.size(), 1.0);
  std::vector<TrailInformation> rank_k = candidates;
  for (TrailInformation& t : rank_k) t.F.clear(), t.Fr.clear();
  for (const bool with_h : {false, true}) {
    LogdetObjective start = empty;
    if (with_h) {
      for (size_t i = 1; i < candidates.size(); i += 9) start.add(candidates[i], 1.0);
    }
    const GreedyResult a = greedySelect(start, candidates, p, picks, false);
    const GreedyResult b = greedySelect(start, candidates, p, picks, true);
    ASSERT_EQ(a.chosen, b.chosen) << label << " " << with_h;
    ASSERT_EQ(a.gains, b.gains);
    EXPECT_EQ(a.value, b.value);
    EXPECT_LT(b.evaluations, a.evaluations / evaluation_divisor);
    const GreedyResult r = greedySelect(start, rank_k, p, picks, true);
    EXPECT_EQ(r.chosen, b.chosen) << label << " " << with_h;
    EXPECT_NEAR(r.value, b.value, 1e-9 * std::abs(b.value));
  }
}

}  // namespace msvio::test
