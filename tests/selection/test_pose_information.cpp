// Pose states of the information gain (information_gain.h, logdet_greedy.h; `information_states:
// pose`): the rotation Jacobians of the predicted bearings against central differences, Λ_l over
// [p_k; θ_k] against the dense Schur complement, the structured and rank-k log-determinant updates
// against dense log-determinants, lazy greedy against Alg. 1, and a small case where the pose
// objective values the far (bearing-only) trails that the position objective ignores.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "msvio/core/so3.h"
#include "msvio/selection/information_gain.h"
#include "msvio/selection/logdet_greedy.h"
#include "selection/greedy_checks.h"
#include "selection/scene.h"

namespace msvio::selection {
namespace {

using test::randomPose;

double denseLogdet(const Eigen::MatrixXd& M) {
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(M).eigenvalues().array().log().sum();
}

/// The whitened residual with the attitude perturbed R_wb Exp(θ) (body frame).
Eigen::Vector2d residualAt(const Pose& T_wb, const Eigen::Vector3d& dp, const Eigen::Vector3d& dth,
                           const PredictionCamera& cam, const Eigen::Vector3d& u, double s,
                           const Eigen::Vector3d& l) {
  return bearingResidual(T_wb.R() * expSO3(dth), T_wb.p + dp, cam, u, s, l);
}

// ∂r/∂θ_k (and ∂r/∂p_k, unchanged by the pose option) against central differences at 60 random
// states, both weightings; the position blocks are those of the position-only prediction.
TEST(PoseInformation, RotationJacobianMatchesCentralDifferences) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 60; ++trial) {
    PredictionCamera cam;
    cam.T_bc = randomPose(rng, 0.1);
    const Pose T_wb = randomPose(rng, 2.0);
    const Eigen::Vector3d x_c(0.5 * u(rng), 0.4 * u(rng), trial % 3 == 0 ? 40.0 : 3.5 + 2.5 * u(rng));
    const Eigen::Vector3d l = (T_wb * cam.T_bc) * x_c;
    InformationOptions io;
    io.weight_by_distance = trial % 2 == 0;
    io.pose = true;
    Eigen::Matrix<double, 2, 3> F, Fr, F_pos;
    ASSERT_TRUE(predictObservation(T_wb, cam, l, io, &F, &Fr));
    ASSERT_TRUE(predictObservation(T_wb, cam, l, io, &F_pos));
    EXPECT_EQ(F, F_pos);
    const Eigen::Vector3d b = x_c.normalized();
    const double s = io.weight_by_distance ? 1.0 / (cam.sigma_bearing_rad * x_c.norm()) : 1.0;
    Eigen::Matrix<double, 2, 3> Jr, Jp;
    const double h = 1e-6;
    const Eigen::Vector3d z = Eigen::Vector3d::Zero();
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(i);
      Jr.col(i) = (residualAt(T_wb, z, e, cam, b, s, l) - residualAt(T_wb, z, -e, cam, b, s, l)) / (2 * h);
      Jp.col(i) = (residualAt(T_wb, e, z, cam, b, s, l) - residualAt(T_wb, -e, z, cam, b, s, l)) / (2 * h);
    }
    EXPECT_LT((Jr - Fr).norm(), 1e-6 * Fr.norm()) << trial;
    EXPECT_LT((Jp - F).norm(), 1e-6 * F.norm()) << trial;
  }
}

/// n poses along a random line with small rotations, a landmark ahead of the first camera.
struct Track {
  PredictionCamera cam;
  std::vector<Pose> T_wb;
  Eigen::Vector3d l;
};
Track randomTrack(std::mt19937& rng, int n, double depth) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Track t;
  t.cam.T_bc = randomPose(rng, 0.1);
  const Pose T0 = randomPose(rng, 1.0);
  const Eigen::Vector3d dir = 0.15 * Eigen::Vector3d(u(rng), u(rng), u(rng));
  for (int k = 0; k < n; ++k) {
    t.T_wb.push_back(Pose(T0.q * expQuat(Eigen::Vector3d(0.03 * k * Eigen::Vector3d(u(rng), u(rng), u(rng)))),
                          T0.p + k * dir));
  }
  t.l = (t.T_wb[0] * t.cam.T_bc) * Eigen::Vector3d(0.2 * u(rng), 0.2 * u(rng), depth + u(rng));
  return t;
}

// Λ_l over [p_k; θ_k] (6n × 6n) from the QR null space and from the blocks equals the dense Schur
// complement (6.21) of the joint information built from central-difference Jacobians; a common
// translation of all positions is still its null space.
TEST(PoseInformation, TrailInformationIsTheSchurComplementOverPoses) {
  std::mt19937 rng(23);
  int checked = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 3 + trial % 8;
    const Track tr = randomTrack(rng, n, trial % 4 == 0 ? 30.0 : 4.0);
    InformationOptions io;
    io.weight_by_distance = trial % 2 == 1;
    io.pose = true;
    const TrailInformation info = trailInformation(tr.T_wb, tr.cam, tr.l, io);
    ASSERT_EQ(info.U.rows(), 6 * n);
    EXPECT_EQ(info.block, 6);
    if (info.visible_keyframes < 2) continue;
    const int m = info.visible_keyframes;
    EXPECT_EQ(info.U.cols(), 2 * m - 3);
    ASSERT_EQ(info.Fr.size(), static_cast<size_t>(m));
    EXPECT_TRUE(info.U.topRows(info.first_row).isZero(0.0));
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(2 * m, 6 * n + 3);
    int row = 0;
    for (int k = 0; k < n; ++k) {
      const Pose& T = tr.T_wb[static_cast<size_t>(k)];
      Eigen::Matrix<double, 2, 3> F;
      if (!predictObservation(T, tr.cam, tr.l, io, &F)) continue;
      const Eigen::Vector3d x_c = (T * tr.cam.T_bc).inverse() * tr.l;
      const double s = io.weight_by_distance ? 1.0 / (tr.cam.sigma_bearing_rad * x_c.norm()) : 1.0;
      const Eigen::Vector3d b = x_c.normalized();
      const double h = 1e-6;
      const Eigen::Vector3d z = Eigen::Vector3d::Zero();
      const int c = TrailInformation::rowOf(k, n, 6);
      for (int i = 0; i < 3; ++i) {
        const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(i);
        J.block<2, 1>(row, c + i) =
            (residualAt(T, e, z, tr.cam, b, s, tr.l) - residualAt(T, -e, z, tr.cam, b, s, tr.l)) / (2 * h);
        J.block<2, 1>(row, c + 3 + i) =
            (residualAt(T, z, e, tr.cam, b, s, tr.l) - residualAt(T, z, -e, tr.cam, b, s, tr.l)) / (2 * h);
        J.block<2, 1>(row, 6 * n + i) =
            (residualAt(T, z, z, tr.cam, b, s, tr.l + e) - residualAt(T, z, z, tr.cam, b, s, tr.l - e)) / (2 * h);
      }
      row += 2;
    }
    const Eigen::MatrixXd A = J.transpose() * J;  // (6.20) over poses
    const Eigen::MatrixXd schur = A.topLeftCorner(6 * n, 6 * n) -
                                  A.topRightCorner(6 * n, 3) * A.bottomRightCorner<3, 3>().inverse() *
                                      A.topRightCorner(6 * n, 3).transpose();  // (6.21)
    EXPECT_LT((info.lambda() - schur).norm(), 1e-6 * schur.norm()) << trial;
    TrailInformation blocks = info;
    blocks.U.resize(6 * n, 0);
    EXPECT_LT((blocks.lambda() - schur).norm(), 1e-6 * schur.norm()) << trial;
    Eigen::VectorXd shift = Eigen::VectorXd::Zero(6 * n);
    for (int k = 0; k < n; ++k) shift.segment<3>(6 * k) = Eigen::Vector3d(0.3, -0.2, 0.5);
    EXPECT_LT((info.lambda() * shift).norm(), 1e-9 * schur.norm()) << trial;
    ++checked;
  }
  EXPECT_GT(checked, 25);
}

/// The 6.3 hallway's candidates with pose states over a slowly turning future (blocks and U formed).
std::vector<TrailInformation> hallwayPoseCandidates(double z, int per_camera) {
  InformationOptions io;
  io.pose = true;
  return test::hallwayTrailCandidates(z, per_camera, io, true);
}

// The structured gain over poses (the diagonal M_imu of LogdetObjective::poses first, then a
// general M) equals the rank-k form and the dense log-determinant difference; the objective after
// structured and rank-k additions equals the dense log det of M_imu + Σ p Λ_l.
TEST(PoseInformation, LogdetUpdatesMatchTheDenseLogdet) {
  for (const double z : {0.5, 1.6}) {
    const std::vector<TrailInformation> info = hallwayPoseCandidates(z, 40);
    ASSERT_GE(info.size(), 40u);
    std::mt19937 rng(3);
    std::uniform_int_distribution<size_t> pick(0, info.size() - 1);
    std::uniform_real_distribution<double> w(0.2, 1.0);
    const double sp = 0.1, sr = 0.01;
    LogdetObjective f = LogdetObjective::poses(10, sp, sr), f_rank = LogdetObjective::poses(10, sp, sr);
    ASSERT_TRUE(f.ok());
    Eigen::VectorXd d(60);
    for (int k = 0; k < 10; ++k) d.segment<6>(6 * k) << 1 / (sp * sp), 1 / (sp * sp), 1 / (sp * sp), 1 / (sr * sr),
        1 / (sr * sr), 1 / (sr * sr);
    Eigen::MatrixXd M = d.asDiagonal();
    EXPECT_NEAR(f.value(), denseLogdet(M), 1e-10 * std::abs(denseLogdet(M)));
    int structured = 0;
    for (int step = 0; step < 40; ++step) {
      const TrailInformation& t = info[pick(rng)];
      const double p = step % 3 == 0 ? 1.0 : w(rng);
      const Eigen::MatrixXd L = t.U * t.U.transpose();
      if (t.structured()) {
        ++structured;
        TrailInformation blocks = t;
        blocks.U.resize(60, 0);
        EXPECT_LT((blocks.lambda() - L).norm(), 1e-9 * L.norm());
      }
      const double dense = denseLogdet(M + p * L) - denseLogdet(M);
      EXPECT_NEAR(f.gain(t, p), dense, 1e-7 * std::max(1.0, dense)) << step;
      EXPECT_NEAR(f.gain(t, p), f_rank.gain(t.U, p, t.first_row), 1e-9 * std::max(1.0, dense)) << step;
      EXPECT_NEAR(f.gain(t.U, p, t.first_row), f_rank.gain(t, p), 1e-9 * std::max(1.0, dense)) << step;
      if (step % 2 == 0) {
        f.add(t, p);
      } else {
        f.add(t.U, p, t.first_row);
      }
      f_rank.add(t.U, p, t.first_row);
      M += p * L;
      EXPECT_NEAR(f.value(), denseLogdet(M), 1e-9 * std::abs(denseLogdet(M))) << step;
      EXPECT_NEAR(f.value(), f_rank.value(), 1e-10 * std::abs(denseLogdet(M))) << step;
    }
    EXPECT_GT(structured, 30);
    EXPECT_LT((f.matrix() - M).norm(), 1e-9 * M.norm());
  }
}

// Lazy greedy equals Alg. 1 on pose-state trail blocks, with and without H and with exact ties,
// and picks what the rank-k form of the same Λ_l picks.
TEST(PoseInformation, LazyGreedyEqualsGreedy) {
  for (const double z : {0.5, 1.6}) {
    test::expectLazyGreedyEqualsGreedy(hallwayPoseCandidates(z, 60), LogdetObjective::poses(10, 0.1, 0.01), 40, 2,
                                       "z " + std::to_string(z));
  }
}

// The bench_selection problem (300 landmarks 2-8 m ahead, 10 future poses 0.3 s apart moving
// sideways and forward while yawing; both objectives): a structured add() keeps P = M⁻¹ by a
// rank-(2m − 3) downdate instead of refactoring M, so over long selections (60 and 150 picks, H of
// 30) the structured lazy greedy must still pick exactly what the rank-k form (L⁻¹U by forward
// substitution on a Cholesky factor updated by rank-1 steps, no P at all) picks, in the same
// order, with the same gains (1e-9 relative) and f(G) (1e-10); and after 150 structured additions
// every candidate's gain equals the dense log-determinant difference (1e-7).
TEST(PoseInformation, CovarianceDowndatesGiveTheRankKSelections) {
  for (const int n : {10, 5}) {
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<Pose> future;
    for (int k = 1; k <= n; ++k) {
      const double t = 0.3 * k;
      future.emplace_back(Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * t, Eigen::Vector3d::UnitY())),
                          Eigen::Vector3d(0.7 * t, 0.1 * t, 0.7 * t));
    }
    std::vector<Eigen::Vector3d> landmarks;
    while (landmarks.size() < 300) {
      const double z = 5.0 + 3.0 * u(rng);
      landmarks.emplace_back(z * 0.75 * u(rng), z * 0.5 * u(rng), z);
    }
    const PredictionCamera cam;
    for (const bool pose : {false, true}) {
      InformationOptions io;
      io.pose = pose;
      io.low_rank_factor = true;
      std::vector<TrailInformation> c;
      int informative = 0;
      for (const Eigen::Vector3d& l : landmarks) {
        c.push_back(trailInformation(future, cam, l, io));
        informative += c.back().structured() ? 1 : 0;
      }
      ASSERT_GT(informative, 150) << n;
      std::vector<TrailInformation> rank_k = c;
      for (TrailInformation& t : rank_k) t.F.clear(), t.Fr.clear();
      const LogdetObjective start = pose ? LogdetObjective::poses(n, 0.1, 0.01) : LogdetObjective(3 * n, 0.1);
      for (const int h : {0, 30}) {
        LogdetObjective from = start;
        for (int i = 0; i < h; ++i) from.add(c[static_cast<size_t>(i)], 1.0);
        std::vector<TrailInformation> rest(c.begin() + h, c.end()), rest_k(rank_k.begin() + h, rank_k.end());
        const std::vector<double> p(rest.size(), 1.0);
        for (const int picks : {60, 150}) {
          const GreedyResult a = greedySelect(from, rest, p, picks, true);
          const GreedyResult b = greedySelect(from, rest_k, p, picks, true);
          ASSERT_EQ(a.chosen, b.chosen) << n << " " << pose << " " << h << " " << picks;
          for (size_t i = 0; i < a.gains.size(); ++i)
            EXPECT_NEAR(a.gains[i], b.gains[i], 1e-9 * std::max(1.0, b.gains[i]));
          EXPECT_NEAR(a.value, b.value, 1e-10 * std::abs(b.value));
        }
      }
      // 150 structured additions in greedy order, then every candidate's gain against dense.
      const GreedyResult g = greedySelect(start, c, std::vector<double>(c.size(), 1.0), 150, true);
      LogdetObjective f = start;
      Eigen::MatrixXd M = f.matrix();
      for (const size_t i : g.chosen) {
        f.add(c[i], 1.0);
        M += c[i].U * c[i].U.transpose();
      }
      const double base = denseLogdet(M);
      EXPECT_NEAR(f.value(), base, 1e-10 * std::abs(base));
      double worst = 0.0;
      for (size_t i = 0; i < c.size(); i += 3) {
        const double dense = denseLogdet(M + c[i].U * c[i].U.transpose()) - base;
        worst = std::max(worst, std::abs(f.gain(c[i], 1.0) - dense) / std::max(1.0, dense));
      }
      EXPECT_LT(worst, 1e-7) << n << " " << pose;
    }
  }
}

// The facade case in small: a body strafing sideways at 1 m/s (5 keyframes 0.1 s apart, a slow
// yaw), 20 landmarks 1.5 m ahead and 20 on a backdrop 40 m ahead. Per observation the far ones
// carry ~700× less about a position (distance²) but as much about the attitude, and they fix the
// relative attitudes that near ones leave coupled to the positions. Measured: mean first gain of
// a far trail / of a near one 6.4 / 49.1 (0.13) with the position objective, 23.2 / 49.3 (0.47)
// with the pose objective; far trails among 10 greedy picks: 0 and 4. Bounds 1.5× of these.
TEST(PoseInformation, ThePoseObjectiveValuesFarTrailsThatThePositionObjectiveIgnores) {
  PredictionCamera cam;  // optical axis = body z
  std::vector<Pose> future;
  for (int k = 1; k <= 5; ++k)
    future.emplace_back(expQuat(Eigen::Vector3d(0.0, 0.03 * k, 0.0)), Eigen::Vector3d(0.1 * k, 0.0, 0.0));
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Vector3d> landmarks;
  for (int i = 0; i < 20; ++i) landmarks.emplace_back(0.25 + 0.4 * u(rng), 0.3 * u(rng), 1.5 + 0.2 * u(rng));
  for (int i = 0; i < 20; ++i) landmarks.emplace_back(8.0 * u(rng), 8.0 * u(rng), 40.0 + 2.0 * u(rng));
  double near_gain[2] = {0, 0}, far_gain[2] = {0, 0};
  int far_picks[2] = {0, 0};
  for (int pose = 0; pose < 2; ++pose) {
    InformationOptions io;
    io.pose = pose == 1;
    std::vector<TrailInformation> info;
    for (const Eigen::Vector3d& l : landmarks) info.push_back(trailInformation(future, cam, l, io));
    const LogdetObjective start = pose ? LogdetObjective::poses(5, 0.1, 0.01) : LogdetObjective(15, 0.1);
    for (size_t i = 0; i < info.size(); ++i) {
      ASSERT_GE(info[i].visible_keyframes, 2) << i;
      (i < 20 ? near_gain : far_gain)[pose] += start.gain(info[i], 1.0) / 20;
    }
    const GreedyResult r = greedySelect(start, info, std::vector<double>(info.size(), 1.0), 10, true);
    for (const size_t i : r.chosen) far_picks[pose] += i >= 20 ? 1 : 0;
  }
  std::printf("mean first gain near / far: position %.3f / %.3f, pose %.3f / %.3f; far picks of 10: "
              "position %d, pose %d\n",
              near_gain[0], far_gain[0], near_gain[1], far_gain[1], far_picks[0], far_picks[1]);
  EXPECT_LT(far_gain[0], 0.2 * near_gain[0]);
  EXPECT_GT(far_gain[1], 0.31 * near_gain[1]);
  EXPECT_EQ(far_picks[0], 0);
  EXPECT_GE(far_picks[1], 3);
}

}  // namespace
}  // namespace msvio::selection
