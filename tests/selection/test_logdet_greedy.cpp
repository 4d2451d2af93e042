// The objective and its maximization (logdet_greedy.h, thesis 6.7-6.14, Alg. 1): incremental
// Cholesky log-determinants against dense ones, greedy against lazy greedy, and the thesis' 6.3
// check that the information-gain choice beats every random even-split trial on f(G).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <random>

#include "msvio/selection/baselines.h"
#include "msvio/selection/logdet_greedy.h"
#include "selection/greedy_checks.h"
#include "selection/scene.h"

namespace msvio::selection {
namespace {

double denseLogdet(const Eigen::MatrixXd& M) {
  // Eigenvalues, not a Cholesky: an independent route to log det.
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(M).eigenvalues().array().log().sum();
}

TrailInformation randomInformation(std::mt19937& rng, int dim, int max_rank) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_int_distribution<int> r(0, max_rank);
  TrailInformation t;
  t.U = Eigen::MatrixXd::NullaryExpr(dim, r(rng), [&]() { return 3.0 * n(rng); });
  return t;
}

// f after rank-k Cholesky updates (6.8-6.14) equals the dense log det of M_imu + Σ p Λ, and each
// gain equals the dense difference (matrix determinant lemma).
TEST(LogdetObjective, IncrementalUpdatesMatchTheDenseLogdet) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> w(0.1, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const int dim = 3 * (2 + trial % 9);
    LogdetObjective f(dim, 0.1);
    Eigen::MatrixXd M = Eigen::MatrixXd::Identity(dim, dim) / 0.01;  // (6.3)
    EXPECT_NEAR(f.value(), denseLogdet(M), 1e-10 * std::abs(denseLogdet(M)));
    for (int step = 0; step < 25; ++step) {
      const TrailInformation t = randomInformation(rng, dim, 12);
      const double p = w(rng);
      const Eigen::MatrixXd M_next = M + p * t.lambda();
      const double dense_gain = denseLogdet(M_next) - denseLogdet(M);
      EXPECT_NEAR(f.gain(t.U, p), dense_gain, 1e-8 * std::max(1.0, std::abs(dense_gain)));
      // Leading zero rows skipped (first_row): the same gain and update.
      TrailInformation z = t;
      const int first = 3 * (step % (dim / 3));
      z.U.topRows(first).setZero();
      const double dense_z = denseLogdet(M + p * z.lambda()) - denseLogdet(M);
      EXPECT_NEAR(f.gain(z.U, p, first), dense_z, 1e-8 * std::max(1.0, std::abs(dense_z)));
      LogdetObjective fz = f;
      fz.add(z.U, p, first);
      EXPECT_NEAR(fz.value(), denseLogdet(M + p * z.lambda()), 1e-9 * std::abs(denseLogdet(M)));
      f.add(t.U, p);
      M = M_next;
      EXPECT_NEAR(f.value(), denseLogdet(M), 1e-9 * std::abs(denseLogdet(M))) << trial << " " << step;
    }
    EXPECT_LT((f.matrix() - M).norm(), 1e-9 * M.norm());
  }
  // A matrix that is not positive definite is refused.
  EXPECT_FALSE(LogdetObjective(Eigen::MatrixXd(-Eigen::MatrixXd::Identity(3, 3))).ok());
}

/// The 6.3 hallway's candidates with position states (the structured blocks and U both formed).
std::vector<TrailInformation> hallwayCandidates(double z, int per_camera) {
  return test::hallwayTrailCandidates(z, per_camera, InformationOptions{}, false);
}

// The structured gain (2m × 2m, from the blocks F_k) equals the rank-k form (U) and the dense
// log-determinant difference, for isotropic M (the first pick: block-diagonal A) and after
// structured and rank-k additions; Λ from the blocks equals U Uᵀ; both additions give the same M.
TEST(LogdetObjective, StructuredGainEqualsTheRankKForm) {
  for (const double z : {0.5, 1.6}) {
    const std::vector<TrailInformation> info = hallwayCandidates(z, 40);
    ASSERT_GE(info.size(), 40u);
    std::mt19937 rng(3);
    std::uniform_int_distribution<size_t> pick(0, info.size() - 1);
    std::uniform_real_distribution<double> w(0.2, 1.0);
    LogdetObjective f(30, 0.1), f_rank(30, 0.1);
    Eigen::MatrixXd M = Eigen::MatrixXd::Identity(30, 30) / 0.01;
    int structured = 0;
    for (int step = 0; step < 40; ++step) {
      const TrailInformation& t = info[pick(rng)];
      const double p = step % 3 == 0 ? 1.0 : w(rng);
      if (t.structured()) {
        ++structured;
        TrailInformation blocks = t;
        blocks.U.resize(30, 0);
        EXPECT_LT((blocks.lambda() - t.U * t.U.transpose()).norm(), 1e-9 * (t.U * t.U.transpose()).norm());
      }
      const double dense = denseLogdet(M + p * t.U * t.U.transpose()) - denseLogdet(M);
      EXPECT_NEAR(f.gain(t, p), dense, 1e-7 * std::max(1.0, dense)) << step;
      EXPECT_NEAR(f.gain(t, p), f_rank.gain(t.U, p, t.first_row), 1e-9 * std::max(1.0, dense)) << step;
      // The structured objective's rank-k form and the rank-k objective's structured form too.
      EXPECT_NEAR(f.gain(t.U, p, t.first_row), f_rank.gain(t, p), 1e-9 * std::max(1.0, dense)) << step;
      if (step % 2 == 0) {
        f.add(t, p);
      } else {
        f.add(t.U, p, t.first_row);
      }
      f_rank.add(t.U, p, t.first_row);
      M += p * t.U * t.U.transpose();
      EXPECT_NEAR(f.value(), denseLogdet(M), 1e-9 * std::abs(denseLogdet(M))) << step;
      EXPECT_NEAR(f.value(), f_rank.value(), 1e-10 * std::abs(denseLogdet(M))) << step;
    }
    EXPECT_GT(structured, 30);
    EXPECT_LT((f.matrix() - M).norm(), 1e-9 * M.norm());
  }
}

/// Trail blocks (TrailInformation's structured form, no U) of random Jacobians at the visible
/// keyframes `seen` of an n-keyframe horizon, s rows per keyframe (3: positions, 6: poses).
TrailInformation randomTrailBlocks(std::mt19937& rng, const std::vector<int>& seen, int n, int s) {
  std::normal_distribution<double> g(0.0, 1.0);
  TrailInformation t;
  t.block = s;
  t.visible_keyframes = static_cast<int>(seen.size());
  Eigen::Matrix3d EtE = Eigen::Matrix3d::Zero();
  for (const int k : seen) {
    const Eigen::Matrix<double, 2, 3> F = Eigen::Matrix<double, 2, 3>::NullaryExpr([&]() { return 20.0 * g(rng); });
    t.F.push_back(F);
    if (s == 6) t.Fr.push_back(Eigen::Matrix<double, 2, 3>::NullaryExpr([&]() { return 5.0 * g(rng); }));
    t.rows.push_back(TrailInformation::rowOf(k, n, s));
    EtE += F.transpose() * F;
  }
  t.first_row = t.rows.back();
  t.logdet_EtE = std::log(EtE.determinant());
  t.U.resize(s * n, 0);
  return t;
}

// The structured gain's kernels (blocks of p F̃ P F̃ᵀ, the LDLᵀ of [A, E; Eᵀ, 0] two pivots per pass,
// with a lone last pivot for odd m) and the covariance downdate behind them (P −= Z Zᵀ with its
// odd tails k mod 4 = 1 and 3) against dense log-determinants, for every visible-keyframe count
// m = 2 … 12 (and gaps between the visible keyframes), positions and poses, against a general P.
// Measured: gains within 1.8e-13 (relative to max(1, gain)) of the dense difference, f within 7.5e-16.
TEST(LogdetObjective, StructuredKernelsMatchTheDenseLogdetForEveryVisibleCount) {
  constexpr int n = 12;
  for (const int s : {3, 6}) {
    std::mt19937 rng(11 + s);
    std::uniform_real_distribution<double> w(0.2, 1.0);
    LogdetObjective f = s == 6 ? LogdetObjective::poses(n, 0.1, 0.01) : LogdetObjective(3 * n, 0.1);
    Eigen::MatrixXd M = f.matrix();
    int checked = 0;
    for (int round = 0; round < 3; ++round) {
      for (int m = 2; m <= n; ++m) {
        std::vector<int> seen(static_cast<size_t>(m));
        for (int a = 0; a < m; ++a) seen[static_cast<size_t>(a)] = a;  // a prefix, as a trail seen now
        if (round == 2 && m < n) {
          std::vector<int> all(n);
          for (int k = 0; k < n; ++k) all[static_cast<size_t>(k)] = k;
          std::shuffle(all.begin(), all.end(), rng);
          seen.assign(all.begin(), all.begin() + m);  // any m keyframes, gaps between them
          std::sort(seen.begin(), seen.end());
        }
        const TrailInformation t = randomTrailBlocks(rng, seen, n, s);
        const double p = w(rng);
        const Eigen::MatrixXd L = t.lambda();
        const double dense = denseLogdet(M + p * L) - denseLogdet(M);
        const double gain = f.gain(t, p);
        EXPECT_NEAR(gain, dense, 3e-13 * std::max(1.0, dense)) << "s " << s << " m " << m << " round " << round;
        f.add(t, p);  // the downdate of P (d ≥ 24), read by the next gain
        M += p * L;
        EXPECT_NEAR(f.value(), denseLogdet(M), 1.2e-15 * std::abs(denseLogdet(M))) << "s " << s << " m " << m;
        ++checked;
      }
    }
    EXPECT_EQ(checked, 33);
  }
}

// Lazy greedy picks exactly what Alg. 1 picks — same order, same gains — on random instances
// with duplicated candidates (exact ties), zero-information candidates and budgets beyond the
// number of candidates, in fewer evaluations.
TEST(Greedy, LazyGreedyEqualsGreedy) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> w(0.2, 1.0);
  long greedy_evals = 0, lazy_evals = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const int dim = 3 * (3 + trial % 8);
    const int n = 5 + trial * 3;
    std::vector<TrailInformation> c;
    std::vector<double> p;
    for (int i = 0; i < n; ++i) {
      if (i % 7 == 3) {
        c.push_back(c[static_cast<size_t>(i - 1)]);  // an exact duplicate: ties
        p.push_back(p.back());
      } else {
        c.push_back(randomInformation(rng, dim, 8));  // rank 0 now and then: Λ = 0
        p.push_back(i % 5 == 0 ? 1.0 : w(rng));
      }
    }
    const int count = trial % 4 == 0 ? n + 3 : n / 3;
    LogdetObjective start(dim, 0.2);
    if (trial % 2 == 1) start.add(randomInformation(rng, dim, 6).U, 1.0);  // some H
    const GreedyResult a = greedySelect(start, c, p, count, false);
    const GreedyResult b = greedySelect(start, c, p, count, true);
    ASSERT_EQ(a.chosen, b.chosen) << trial;
    ASSERT_EQ(a.gains, b.gains) << trial;
    EXPECT_EQ(a.value, b.value);
    EXPECT_EQ(a.chosen.size(), static_cast<size_t>(std::min(count, n)));
    // Diminishing returns (submodularity): each pick gains no more than the one before.
    for (size_t i = 1; i < a.gains.size(); ++i) EXPECT_LE(a.gains[i], a.gains[i - 1] * (1 + 1e-9) + 1e-12);
    greedy_evals += a.evaluations;
    lazy_evals += b.evaluations;
  }
  EXPECT_LT(lazy_evals, greedy_evals / 3);
  std::printf("gain evaluations: greedy %ld, lazy %ld\n", greedy_evals, lazy_evals);
}

// The same on real trail information (the structured gain): lazy greedy equals Alg. 1 with and
// without H, with exact duplicates; and it picks what the rank-k form picks.
TEST(Greedy, LazyGreedyEqualsGreedyOnTrailBlocks) {
  for (const double z : {0.5, 1.6}) {
    test::expectLazyGreedyEqualsGreedy(hallwayCandidates(z, 60), LogdetObjective(30, 0.1), 40, 3,
                                       "z " + std::to_string(z));
  }
}

// The thesis' 6.3 simulation: forward + downward cameras in the 4 × 2 × 2 m hallway, budget 10,
// H = ∅, constant quality. The greedy f(G) is at least that of every one of 50 random even-split
// trials, near the ceiling (hall-ceiling) and near the floor (hall-floor); near the floor the
// downward camera's floor features leave the view fast, so the choice leans to the forward camera.
TEST(Greedy, InformationGainBeatsEveryRandomEvenSplitTrial) {
  for (const double z : {1.6, 0.5}) {
    std::mt19937 rng(4);
    const std::vector<Eigen::Vector3d> landmarks = test::hallwayFeatures(rng, 12.0, 3.0);
    const std::vector<PredictionCamera> cams = test::forwardAndDownCameras();
    const std::vector<Pose> future = test::hallwayPoses(5, 0.0, 0.3, z);  // 5 keyframes (6.3)
    const Pose now(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, z));
    InformationOptions io;
    std::vector<TrailInformation> info;
    std::vector<int> cam_of;
    std::vector<Eigen::Vector3d> bearing;
    for (int c = 0; c < 2; ++c) {
      for (const Eigen::Vector3d& l : landmarks) {
        Eigen::Matrix<double, 2, 3> F;
        if (!predictObservation(now, cams[static_cast<size_t>(c)], l, io, &F)) continue;  // visible now
        info.push_back(trailInformation(future, cams[static_cast<size_t>(c)], l, io));
        cam_of.push_back(c);
        bearing.push_back(((now * cams[static_cast<size_t>(c)].T_bc).inverse() * l).normalized());
      }
    }
    ASSERT_GT(info.size(), 50u);
    const std::vector<double> p(info.size(), 1.0);
    const LogdetObjective empty(15, 0.1);
    const GreedyResult greedy = greedySelect(empty, info, p, 10, true);
    ASSERT_EQ(greedy.chosen.size(), 10u);
    int forward = 0;
    for (const size_t i : greedy.chosen) forward += cam_of[i] == 0 ? 1 : 0;
    std::mt19937_64 trial_rng(1);
    double worst_margin = 1e300, mean_even = 0.0;
    for (int trial = 0; trial < 50; ++trial) {
      const std::vector<size_t> even =
          evenSplitSelect(cam_of, bearing, std::vector<char>(info.size(), 0), 10, trial_rng);
      ASSERT_EQ(even.size(), 10u);
      LogdetObjective f = empty;
      for (const size_t i : even) f.add(info[i].U, 1.0);
      worst_margin = std::min(worst_margin, greedy.value - f.value());
      mean_even += f.value() / 50;
    }
    std::printf("height %.1f m: greedy f %.2f, even split mean %.2f, worst margin %.2f, forward %d of 10\n",
                z, greedy.value, mean_even, worst_margin, forward);
    EXPECT_GE(worst_margin, 0.0) << "height " << z;
    if (z < 1.0) {
      EXPECT_GE(forward, 7);
    }
  }
}

// Even split (5.3.3): the quota follows the cameras' totals (kept included) and moves to the other
// camera when one runs out; inside a camera the choice spreads out (max-min angle).
TEST(Baselines, EvenSplitQuotasAndSpread) {
  std::vector<int> cam_of;
  std::vector<Eigen::Vector3d> bearing;
  // Camera 0: 20 bearings on a fan; camera 1: 3.
  for (int i = 0; i < 20; ++i) {
    cam_of.push_back(0);
    const double a = -0.5 + i / 19.0;
    bearing.emplace_back(std::sin(a), 0, std::cos(a));
  }
  for (int i = 0; i < 3; ++i) {
    cam_of.push_back(1);
    bearing.emplace_back(0.1 * i, 0, 1);
  }
  for (auto& b : bearing) b.normalize();
  std::mt19937_64 rng(3);
  std::vector<char> kept(cam_of.size(), 0);
  const std::vector<size_t> ten = evenSplitSelect(cam_of, bearing, kept, 10, rng);
  ASSERT_EQ(ten.size(), 10u);
  int in1 = 0;
  for (const size_t i : ten) in1 += cam_of[i];
  EXPECT_EQ(in1, 3);  // camera 1 gives its unused share (5 − 3) to camera 0
  // Camera 0 keeps 4 already: of 6 new slots camera 1 fills up to its 3 candidates, camera 0 takes 3.
  kept.assign(cam_of.size(), 0);
  for (int i = 0; i < 4; ++i) kept[static_cast<size_t>(i)] = 1;
  const std::vector<size_t> six = evenSplitSelect(cam_of, bearing, kept, 6, rng);
  ASSERT_EQ(six.size(), 6u);
  in1 = 0;
  for (const size_t i : six) {
    EXPECT_FALSE(kept[i]);
    in1 += cam_of[i];
  }
  EXPECT_EQ(in1, 3);
  // Max-min angle: after the random start, the second pick is the fan's end farthest from it.
  std::vector<int> fan(cam_of.begin(), cam_of.begin() + 20);
  std::vector<Eigen::Vector3d> fan_b(bearing.begin(), bearing.begin() + 20);
  for (int trial = 0; trial < 20; ++trial) {
    const std::vector<size_t> three = evenSplitSelect(fan, fan_b, std::vector<char>(20, 0), 3, rng);
    ASSERT_EQ(three.size(), 3u);
    const size_t far_end = three[0] < 10 ? 19 : 0;
    EXPECT_EQ(three[1], far_end) << three[0];
  }
}

TEST(Baselines, RandomIsUniformDeterministicAndSkipsKeptTrails) {
  std::vector<char> kept(100, 0);
  for (int i = 0; i < 100; i += 10) kept[static_cast<size_t>(i)] = 1;
  std::mt19937_64 a(9), b(9);
  const std::vector<size_t> x = randomSelect(kept, 30, a), y = randomSelect(kept, 30, b);
  EXPECT_EQ(x, y);
  ASSERT_EQ(x.size(), 30u);
  std::vector<size_t> sorted = x;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(std::unique(sorted.begin(), sorted.end()), sorted.end());
  for (const size_t i : x) EXPECT_FALSE(kept[i]);
  EXPECT_EQ(randomSelect(kept, 500, a).size(), 90u);
  // Uniform: over many draws every free index is picked about equally often.
  std::vector<int> hits(100, 0);
  for (int r = 0; r < 3000; ++r) {
    for (const size_t i : randomSelect(kept, 9, a)) ++hits[i];
  }
  for (size_t i = 0; i < 100; ++i) {
    if (kept[i]) {
      EXPECT_EQ(hits[i], 0);
    } else {
      EXPECT_NEAR(hits[i], 300, 75) << i;
    }
  }
}

}  // namespace
}  // namespace msvio::selection
