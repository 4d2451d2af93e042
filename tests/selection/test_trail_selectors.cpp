// The policies behind the window's TrailSelector seam (trail_selectors.h): built from the options,
// inside a real window — budget, the kept set H of 6.1, per-camera counts — and the option checks.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <string>

#include "backend/synthetic_window.h"
#include "msvio/backend/sliding_window.h"
#include "msvio/io/trajectory_io.h"
#include "msvio/selection/trail_selectors.h"

namespace msvio::selection {
namespace {

using test::SyntheticFlight;

// The default strategy builds the window's own LongestTrailsFirst: same solution, bit for bit.
TEST(TrailSelectors, TheDefaultStrategyIsTheWindowsLongestFirst) {
  const SyntheticFlight flight(12);
  SlidingWindowOptions wo;
  wo.max_features = 30;
  ASSERT_EQ(wo.selection.strategy, TrailSelectionStrategy::kLongest);
  auto a = flight.start(wo), b = flight.start(wo);
  b->setTrailSelector(makeTrailSelector(wo, {flight.cam}));
  ASSERT_TRUE(a->optimize().ok());
  ASSERT_TRUE(b->optimize().ok());
  EXPECT_EQ(test::windowStateBits(*a), test::windowStateBits(*b));
}

// Each policy fills the budget, keeps H across optimizations (|G ∪ H| ≤ L, 6.1) and reports the
// per-camera count; it is deterministic (two windows, same choices, same bits).
TEST(TrailSelectors, EveryPolicyFillsTheBudgetAndKeepsItsTrails) {
  const SyntheticFlight flight(14);
  for (const TrailSelectionStrategy s :
       {TrailSelectionStrategy::kInformationGain, TrailSelectionStrategy::kEvenSplit,
        TrailSelectionStrategy::kRandom}) {
    SCOPED_TRACE(enumName(s));
    SlidingWindowOptions wo;
    wo.max_features = 25;
    wo.selection.strategy = s;
    wo.selection.keyframe_spacing_s = 0.0;  // the window's own spacing
    std::vector<double> bits[2];
    for (int run = 0; run < 2; ++run) {
      auto w = flight.start(wo, 10);
      auto sel = makeTrailSelector(wo, {flight.cam});
      auto* keeping = dynamic_cast<KeepingTrailSelector*>(sel.get());
      ASSERT_NE(keeping, nullptr);
      w->setTrailSelector(std::move(sel));
      for (size_t k = 10; k < flight.states.size(); ++k) {
        auto r = w->optimize();
        ASSERT_TRUE(r.ok()) << r.status().message();
        EXPECT_EQ(r->num_features, 25);
        ASSERT_EQ(r->features_per_camera.size(), 1u);
        EXPECT_EQ(r->features_per_camera[0], 25);
        EXPECT_EQ(keeping->lastStats().kept + keeping->lastStats().chosen, 25);
        if (k > 10) {
          EXPECT_GT(keeping->lastStats().kept, 15);  // most trails continue
        }
        if (s == TrailSelectionStrategy::kInformationGain) {
          if (keeping->lastStats().chosen > 0) {
            EXPECT_GT(keeping->lastStats().evaluations, 0);
          }
          EXPECT_TRUE(std::isfinite(keeping->lastStats().value));
        }
        ASSERT_TRUE(w->marginalize().ok());
        ASSERT_TRUE(flight.add(*w, k).ok());
      }
      bits[run] = test::windowStateBits(*w);
    }
    EXPECT_EQ(bits[0], bits[1]);
  }
}

// Greedy and lazy greedy give the same window solution, with position and with pose states; the
// two objectives choose differently.
TEST(TrailSelectors, LazyAndFullGreedyGiveTheSameWindow) {
  const SyntheticFlight flight(12);
  SlidingWindowOptions wo;
  wo.max_features = 20;
  wo.selection.strategy = TrailSelectionStrategy::kInformationGain;
  std::vector<double> by_states[2];
  for (const InformationStates states : {InformationStates::kPosition, InformationStates::kPose}) {
    SCOPED_TRACE(enumName(states));
    wo.selection.information_states = states;
    std::vector<double> bits[2];
    for (int lazy = 0; lazy < 2; ++lazy) {
      wo.selection.lazy = lazy == 1;
      auto w = flight.start(wo);
      auto sel = makeTrailSelector(wo, {flight.cam});
      auto* keeping = dynamic_cast<KeepingTrailSelector*>(sel.get());
      w->setTrailSelector(std::move(sel));
      auto r = w->optimize();
      ASSERT_TRUE(r.ok());
      EXPECT_EQ(r->num_features, 20);
      EXPECT_TRUE(std::isfinite(keeping->lastStats().value));
      bits[lazy] = test::windowStateBits(*w);
    }
    EXPECT_EQ(bits[0], bits[1]);
    by_states[states == InformationStates::kPose ? 1 : 0] = bits[0];
  }
  EXPECT_NE(by_states[0], by_states[1]);
}

// Scoring the window's own observations (window_keyframes): the information gain then prefers
// the trails with more observations in the window, which is what they give this optimization;
// the thesis' objective (0) scores only the predicted ones. Both fill the budget, and the value of
// the chosen set includes the window's keyframes.
TEST(TrailSelectors, ScoringTheWindowPrefersTrailsWithMoreObservations) {
  struct Recording final : TrailSelector {
    std::unique_ptr<TrailSelector> inner;
    double mean_observers = 0.0;
    std::vector<size_t> select(const SlidingWindow& window, const std::vector<TrailCandidate>& candidates,
                               int max_features) override {
      std::vector<size_t> out = inner->select(window, candidates, max_features);
      mean_observers = 0.0;
      for (const size_t i : out) mean_observers += static_cast<double>(candidates[i].observers.size()) / out.size();
      return out;
    }
  };
  const SyntheticFlight flight(12);
  double mean_observers[2] = {0.0, 0.0};
  for (const int window_keyframes : {0, 10}) {
    SlidingWindowOptions wo;
    wo.max_features = 10;
    wo.selection.strategy = TrailSelectionStrategy::kInformationGain;
    wo.selection.window_keyframes = window_keyframes;
    auto w = flight.start(wo);
    auto rec = std::make_unique<Recording>();
    rec->inner = makeTrailSelector(wo, {flight.cam});
    Recording* r = rec.get();
    w->setTrailSelector(std::move(rec));
    auto result = w->optimize();
    ASSERT_TRUE(result.ok()) << result.status().message();
    EXPECT_EQ(result->num_features, 10);
    mean_observers[window_keyframes == 0 ? 0 : 1] = r->mean_observers;
  }
  std::printf("mean observers of the 10 chosen trails: coming window only %.2f, with the window %.2f\n",
              mean_observers[0], mean_observers[1]);
  EXPECT_GT(mean_observers[1], mean_observers[0]);
}

// A reference trajectory callback replaces the extrapolation where it answers.
TEST(TrailSelectors, AReferenceTrajectoryIsUsedWhereItAnswers) {
  const SyntheticFlight flight(10);
  SlidingWindowOptions wo;
  auto w = flight.start(wo);
  int asked = 0;
  const Pose fixed(Eigen::Quaterniond::Identity(), Eigen::Vector3d(1, 2, 3));
  ReferenceTrajectoryPredictor ref([&](Timestamp t) -> std::optional<Pose> {
    ++asked;
    if (t > w->latest().t_ns + 250'000'000) return std::nullopt;
    return fixed;
  });
  std::vector<Timestamp> times;
  for (int j = 1; j <= 5; ++j) times.push_back(w->latest().t_ns + j * 100'000'000);
  const std::vector<Pose> T = ref.predict(*w, times);
  const std::vector<Pose> cv = ConstantVelocityPredictor().predict(*w, times);
  ASSERT_EQ(T.size(), 5u);
  EXPECT_EQ(asked, 5);
  EXPECT_EQ(T[1].p, fixed.p);
  EXPECT_EQ(T[4].p, cv[4].p);
  EXPECT_LT((cv[0].p - (w->latest().p + 0.1 * w->latest().v)).norm(), 1e-12);
}

// A reference trajectory from a TUM file (loadReferenceTrajectory, `msvio run --reference`): the
// ground truth written in a frame turned by 0.7 rad of yaw and shifted is aligned at the newest
// keyframe (4-DOF, 6.4), so the predicted poses are the ground truth — at its samples exactly up to
// rounding, between them its interpolation; times past the file's end fall back to constant
// velocity; the information-gain selector runs on it; bad files are refused with the path named.
TEST(TrailSelectors, AReferenceFileGivesTheGroundTruthAlignedAtTheNewestKeyframe) {
  const SyntheticFlight flight(12);
  SlidingWindowOptions wo;
  wo.max_features = 20;
  wo.selection.strategy = TrailSelectionStrategy::kInformationGain;
  auto w = flight.start(wo, 8);
  const Pose shift(Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ())), Eigen::Vector3d(1, -2, 0.5));
  Trajectory ref;
  for (const NavState& x : flight.states) ref.push_back({x.t_ns, shift * Pose(x.q, x.p)});
  const std::string path = ::testing::TempDir() + "/selection_reference.tum";
  ASSERT_TRUE(io::writeTumTrajectory(path, ref).ok());
  auto predictor = loadReferenceTrajectory(path);
  ASSERT_TRUE(predictor.ok()) << predictor.status().message();
  std::vector<Timestamp> times;
  for (size_t k = 8; k < flight.states.size(); ++k) times.push_back(flight.states[k].t_ns);
  const Timestamp mid = (flight.states[9].t_ns + flight.states[10].t_ns) / 2;
  times.push_back(mid);
  times.push_back(flight.states.back().t_ns + 50'000'000);  // past the file's end
  const std::vector<Pose> T = (*predictor)->predict(*w, times);
  ASSERT_EQ(T.size(), times.size());
  for (size_t k = 8; k < flight.states.size(); ++k) {
    const NavState& x = flight.states[k];
    EXPECT_LT((T[k - 8].p - x.p).norm(), 1e-9) << k;
    EXPECT_LT(T[k - 8].q.angularDistance(x.q), 1e-9) << k;
  }
  Trajectory gt;
  for (const NavState& x : flight.states) gt.push_back({x.t_ns, Pose(x.q, x.p)});
  const std::optional<Pose> gt_mid = interpolatePose(gt, mid);
  ASSERT_TRUE(gt_mid.has_value());
  EXPECT_LT((T[times.size() - 2].p - gt_mid->p).norm(), 1e-9);
  EXPECT_GT((T[times.size() - 2].p - flight.states[9].p).norm(), 1e-3);  // between the samples
  const std::vector<Pose> cv = ConstantVelocityPredictor().predict(*w, times);
  EXPECT_EQ(T.back().p, cv.back().p);
  // The selector takes it (makeTrailSelector's predictor) and fills the budget.
  w->setTrailSelector(makeTrailSelector(wo, {flight.cam}, *predictor));
  auto r = w->optimize();
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->num_features, 20);
  // Bad files: missing, one pose, no valid row — each names the file.
  for (const std::string& bad : {std::string("one"), std::string("garbage")}) {
    const std::string f = ::testing::TempDir() + "/selection_reference_" + bad + ".tum";
    std::ofstream(f) << (bad == "one" ? "1.0 0 0 0 0 0 0 1\n" : "1.0 0 0 x 0 0 0 1\n");
    const auto loaded = loadReferenceTrajectory(f);
    ASSERT_FALSE(loaded.ok()) << bad;
    EXPECT_NE(loaded.status().message().find(f), std::string::npos) << loaded.status().message();
  }
  const auto missing = loadReferenceTrajectory(::testing::TempDir() + "/no_such_reference.tum");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("no_such_reference.tum"), std::string::npos);
}

// yawPositionAlignment: the yaw of R_to R_fromᵀ and the translation that takes `from` onto `to`.
TEST(MotionPrediction, YawPositionAlignmentTakesOnePoseOntoAnother) {
  const Pose from(Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 0.1, 1).normalized())),
                  Eigen::Vector3d(1, 2, 3));
  const Pose yawed(Eigen::Quaterniond(Eigen::AngleAxisd(-1.1, Eigen::Vector3d::UnitZ())), Eigen::Vector3d(-4, 0.5, 2));
  const Pose to = yawed * from;
  const Pose a = yawPositionAlignment(from, to);
  EXPECT_LT(((a * from).p - to.p).norm(), 1e-12);
  EXPECT_LT((a * from).q.angularDistance(to.q), 1e-12);
  EXPECT_LT(a.q.angularDistance(yawed.q), 1e-12);
}

// Records what the window offered and what the wrapped policy chose.
class RecordingSelector final : public TrailSelector {
 public:
  explicit RecordingSelector(std::unique_ptr<TrailSelector> inner) : inner_(std::move(inner)) {}
  std::vector<size_t> select(const SlidingWindow& window, const std::vector<TrailCandidate>& candidates,
                             int max_features) override {
    candidates_ = candidates;
    chosen_ = inner_->select(window, candidates, max_features);
    return chosen_;
  }
  std::vector<TrailCandidate> candidates_;
  std::vector<size_t> chosen_;

 private:
  std::unique_ptr<TrailSelector> inner_;
};

// p_l of (6.7) from the Shi-Tomasi score: the score over the best of the same camera, a trail
// without a score 1, and all 1 when off.
TEST(TrailSelectors, QualityWeightsAreTheScoreOverTheCamerasBest) {
  std::vector<TrailCandidate> c(5);
  c[0].cam_id = 0, c[0].quality = 0.02;
  c[1].cam_id = 0, c[1].quality = 0.08;
  c[2].cam_id = 1, c[2].quality = 0.5;
  c[3].cam_id = 1, c[3].quality = 0.25;
  c[4].cam_id = 1, c[4].quality = 0.0;  // unknown
  const std::vector<double> p = qualityWeights(c, true);
  ASSERT_EQ(p.size(), 5u);
  EXPECT_DOUBLE_EQ(p[0], 0.25);
  EXPECT_DOUBLE_EQ(p[1], 1.0);
  EXPECT_DOUBLE_EQ(p[2], 1.0);
  EXPECT_DOUBLE_EQ(p[3], 0.5);
  EXPECT_DOUBLE_EQ(p[4], 1.0);
  EXPECT_EQ(qualityWeights(c, false), std::vector<double>(5, 1.0));
}

// The window hands each candidate the mean of its observations' scores (WindowObservation::quality
// → TrailCandidate::quality; 0 = none known).
TEST(TrailSelectors, TheWindowCarriesTheMeanScoreOfATrail) {
  SyntheticFlight flight(12);
  for (size_t k = 0; k < flight.obs.size(); ++k) {
    for (WindowObservation& o : flight.obs[k]) {
      o.quality = o.feature_id % 4 == 0 ? 0.0 : 0.01 * static_cast<double>(1 + (o.feature_id + static_cast<int64_t>(k)) % 3);
    }
  }
  SlidingWindowOptions wo;
  wo.max_features = 30;
  auto w = flight.start(wo);
  auto rec = std::make_unique<RecordingSelector>(std::make_unique<LongestTrailsFirst>());
  RecordingSelector* r = rec.get();
  w->setTrailSelector(std::move(rec));
  ASSERT_TRUE(w->optimize().ok());
  ASSERT_GT(r->candidates_.size(), 30u);
  for (const TrailCandidate& c : r->candidates_) {
    double sum = 0.0;
    int n = 0;
    for (size_t k = 0; k < flight.obs.size(); ++k) {
      for (const WindowObservation& o : flight.obs[k]) {
        if (o.feature_id == c.feature_id && o.quality > 0.0) sum += o.quality, ++n;
      }
    }
    EXPECT_NEAR(c.quality, n > 0 ? sum / n : 0.0, 1e-15) << c.feature_id;
  }
}

// With quality_weights the information gain prefers the high-score trails: half of the features
// score 50x less than the others.
TEST(TrailSelectors, QualityWeightsSteerTheInformationGainToHighScores) {
  SyntheticFlight flight(12);
  for (auto& frame : flight.obs) {
    for (WindowObservation& o : frame) o.quality = o.feature_id % 2 == 1 ? 0.05 : 0.001;
  }
  int high[2] = {0, 0};
  for (int on = 0; on < 2; ++on) {
    SlidingWindowOptions wo;
    wo.max_features = 20;
    wo.selection.strategy = TrailSelectionStrategy::kInformationGain;
    wo.selection.quality_weights = on == 1;
    auto w = flight.start(wo);
    auto rec = std::make_unique<RecordingSelector>(makeTrailSelector(wo, {flight.cam}));
    RecordingSelector* r = rec.get();
    w->setTrailSelector(std::move(rec));
    ASSERT_TRUE(w->optimize().ok());
    ASSERT_EQ(r->chosen_.size(), 20u);
    for (const size_t i : r->chosen_) high[on] += r->candidates_[i].feature_id % 2 == 1 ? 1 : 0;
  }
  std::printf("high-score picks of 20: off %d, on %d\n", high[0], high[1]);
  EXPECT_LE(high[0], 15);
  EXPECT_GE(high[1], 18);
}

TEST(TrailSelectors, OptionsAreValidatedAndReadFromTheConfig) {
  SlidingWindowOptions wo;
  EXPECT_TRUE(validateOptions(wo).ok());
  wo.selection.horizon_keyframes = 0;
  EXPECT_NE(validateOptions(wo).message().find("selection.horizon_keyframes"), std::string::npos)
      << validateOptions(wo).message();
  wo.selection.horizon_keyframes = 10;
  wo.selection.sigma_imu_m = 0.0;
  EXPECT_NE(validateOptions(wo).message().find("selection.sigma_imu_m"), std::string::npos);
  wo.selection.sigma_imu_m = 0.1;
  wo.selection.sigma_imu_rad = -1.0;
  EXPECT_NE(validateOptions(wo).message().find("selection.sigma_imu_rad"), std::string::npos);
  EXPECT_EQ(SlidingWindowOptions{}.selection.information_states, InformationStates::kPosition);
}

}  // namespace
}  // namespace msvio::selection
