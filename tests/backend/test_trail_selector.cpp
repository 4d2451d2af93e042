// The TrailSelector seam of the window (trail_selector.h): the candidates it is shown, that the
// optimization uses exactly the trails it picks, in its order, and that a bad choice is an error.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <memory>
#include <set>
#include <vector>

#include "backend/synthetic_window.h"
#include "msvio/backend/sliding_window.h"
#include "msvio/backend/trail_selector.h"

namespace msvio {
namespace {

using test::SyntheticFlight;

// Picks the trails with an even feature id, shortest first, and records what it was shown.
class EvenIdsShortestFirst final : public TrailSelector {
 public:
  std::vector<size_t> select(const SlidingWindow& window, const std::vector<TrailCandidate>& candidates,
                             int max_features) override {
    seen = candidates;
    window_size = window.size();
    std::vector<size_t> out;
    for (size_t i = 0; i < candidates.size(); ++i) {
      if (candidates[i].feature_id % 2 == 0) out.push_back(i);
    }
    std::stable_sort(out.begin(), out.end(), [&](size_t a, size_t b) {
      return candidates[a].observers.size() < candidates[b].observers.size();
    });
    if (static_cast<int>(out.size()) > max_features) out.resize(static_cast<size_t>(max_features));
    chosen = out;
    return out;
  }
  std::vector<TrailCandidate> seen;
  std::vector<size_t> chosen;
  size_t window_size = 0;
};

// Returns a fixed answer.
class FixedSelector final : public TrailSelector {
 public:
  explicit FixedSelector(std::vector<size_t> answer) : answer_(std::move(answer)) {}
  std::vector<size_t> select(const SlidingWindow&, const std::vector<TrailCandidate>&, int) override {
    return answer_;
  }

 private:
  std::vector<size_t> answer_;
};

TEST(TrailSelector, CustomSelectorSeesTheCandidatesAndItsChoiceIsOptimized) {
  const SyntheticFlight flight(10);
  SlidingWindowOptions wo;
  wo.max_features = 40;
  auto w = flight.start(wo);
  auto selector = std::make_unique<EvenIdsShortestFirst>();
  EvenIdsShortestFirst* sel = selector.get();
  w->setTrailSelector(std::move(selector));
  auto s = w->optimize();
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(sel->window_size, 10u);

  // The candidates: ordered by (camera, id), enough observers, anchor first, landmarks near the
  // synthetic shell (3-8 m from the origin) for most of them.
  ASSERT_GT(sel->seen.size(), 100u);
  int near_shell = 0;
  for (size_t i = 0; i < sel->seen.size(); ++i) {
    const TrailCandidate& c = sel->seen[i];
    if (i > 0) {
      EXPECT_LT(sel->seen[i - 1].feature_id, c.feature_id);
    }
    ASSERT_GE(static_cast<int>(c.observers.size()), wo.min_feature_keyframes);
    EXPECT_TRUE(std::is_sorted(c.observers.begin(), c.observers.end()));
    EXPECT_GE(c.observers.front(), 0);
    EXPECT_LT(c.observers.back(), 10);
    EXPECT_TRUE(c.p_w.allFinite());
    if (c.p_w.norm() > 2.5 && c.p_w.norm() < 8.5) ++near_shell;
  }
  // Triangulated from the perturbed guesses, a few short trails land far off the shell.
  EXPECT_GT(near_shell, 0.9 * static_cast<double>(sel->seen.size()));
  // The problem holds exactly the chosen trails: their count and their reprojection residuals
  // (one per observer after the anchor).
  ASSERT_EQ(sel->chosen.size(), 40u);
  int residuals = 0;
  for (size_t i : sel->chosen) {
    EXPECT_EQ(sel->seen[i].feature_id % 2, 0);
    residuals += static_cast<int>(sel->seen[i].observers.size()) - 1;
  }
  EXPECT_EQ(s->num_features, 40);
  EXPECT_EQ(s->num_reprojection, residuals);
}

TEST(TrailSelector, TheDefaultIsLongestFirstAndInstallingItChangesNothing) {
  const SyntheticFlight flight(12);
  SlidingWindowOptions wo;
  wo.max_features = 60;
  auto a = flight.start(wo, 11);
  auto b = flight.start(wo, 11);
  b->setTrailSelector(std::make_unique<LongestTrailsFirst>());
  ASSERT_TRUE(a->optimize().ok());
  ASSERT_TRUE(b->optimize().ok());
  const std::vector<double> ba = test::windowStateBits(*a), bb = test::windowStateBits(*b);
  ASSERT_EQ(ba.size(), bb.size());
  EXPECT_EQ(std::memcmp(ba.data(), bb.data(), ba.size() * sizeof(double)), 0);

  // LongestTrailsFirst on its own: by length, ties in candidate order, truncated.
  std::vector<TrailCandidate> c(5);
  const int lengths[5] = {2, 4, 3, 4, 2};
  for (int i = 0; i < 5; ++i) c[i].observers.assign(static_cast<size_t>(lengths[i]), 0);
  LongestTrailsFirst longest;
  EXPECT_EQ(longest.select(*a, c, 3), (std::vector<size_t>{1, 3, 2}));
  EXPECT_EQ(longest.select(*a, c, 10), (std::vector<size_t>{1, 3, 2, 0, 4}));
}

TEST(TrailSelector, AnInvalidChoiceIsAnError) {
  const SyntheticFlight flight(10);
  SlidingWindowOptions wo;
  wo.max_features = 5;
  for (const std::vector<size_t>& bad :
       {std::vector<size_t>{0, 100000}, std::vector<size_t>{1, 1}, std::vector<size_t>{0, 1, 2, 3, 4, 5}}) {
    auto w = flight.start(wo);
    w->setTrailSelector(std::make_unique<FixedSelector>(bad));
    auto s = w->optimize();
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.status().message().find("trail selector"), std::string::npos) << s.status().message();
  }
  // null restores the default.
  auto w = flight.start(wo);
  w->setTrailSelector(std::make_unique<FixedSelector>(std::vector<size_t>{1, 1}));
  w->setTrailSelector(nullptr);
  auto s = w->optimize();
  ASSERT_TRUE(s.ok()) << s.status().message();
  EXPECT_EQ(s->num_features, 5);
}

}  // namespace
}  // namespace msvio
