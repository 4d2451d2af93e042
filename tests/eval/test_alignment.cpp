#include "msvio/eval/alignment.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "msvio/core/so3.h"
#include "msvio/eval/evaluate.h"
#include "msvio/eval/synthetic.h"

namespace msvio::eval {
namespace {

/// Random rotation from a seeded generator.
Eigen::Matrix3d randomRotation(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Quaterniond(Eigen::Vector4d(n(rng), n(rng), n(rng), n(rng)).normalized()).toRotationMatrix();
}

/// x_est = T^-1 (x_gt) with a known similarity: est = (R^T (gt - t)) / s.
Trajectory transformTrajectory(const Trajectory& gt, const Eigen::Matrix3d& R, const Eigen::Vector3d& t, double s) {
  Trajectory est = gt;
  for (auto& sp : est) {
    sp.pose.p = R.transpose() * (sp.pose.p - t) / s;
    sp.pose.q = Eigen::Quaterniond(R.transpose() * sp.pose.R()).normalized();
  }
  return est;
}

double maxPositionError(const Alignment& a, const Trajectory& est, const Trajectory& gt) {
  double e = 0.0;
  for (std::size_t i = 0; i < est.size(); ++i) e = std::max(e, (a.applyPosition(est[i].pose.p) - gt[i].pose.p).norm());
  return e;
}

TEST(Alignment, Se3AndSim3RecoverKnownTransform) {
  std::mt19937_64 rng(11);
  const Trajectory gt = roomFlightTrajectory(20.0, 50.0, 0);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::Matrix3d R = randomRotation(rng);
    const Eigen::Vector3d t(std::uniform_real_distribution<double>(-5, 5)(rng), 2.0 * trial, -1.0);
    // SE(3)
    Trajectory est = transformTrajectory(gt, R, t, 1.0);
    Result<Alignment> a = alignUmeyama([&] {
      std::vector<Eigen::Vector3d> v;
      for (auto& s : est) v.push_back(s.pose.p);
      return v;
    }(), [&] {
      std::vector<Eigen::Vector3d> v;
      for (auto& s : gt) v.push_back(s.pose.p);
      return v;
    }(), false);
    ASSERT_TRUE(a.ok()) << a.status().message();
    EXPECT_LT((a->R - R).norm(), 1e-9);
    EXPECT_LT((a->t - t).norm(), 1e-9);
    EXPECT_DOUBLE_EQ(a->scale, 1.0);
    EXPECT_LT(maxPositionError(*a, est, gt), 1e-9);
    // Sim(3): the same through the full evaluation (ATE position and rotation back to ~0).
    const double s = 0.3 + 0.4 * trial;
    est = transformTrajectory(gt, R, t, s);
    EvalOptions opt;
    opt.alignment.method = "sim3";
    io::GroundTruth g;
    g.poses = gt;
    Result<EvaluationResult> r = evaluateTrajectory(est, g, nullptr, opt);
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_NEAR(r->alignment.scale, s, 1e-9 * s);
    EXPECT_LT(r->ate.translation.max, 1e-9);
    EXPECT_LT(r->ate.rotation.max, 1e-7);  // [deg]
    EXPECT_LT(r->rpe.front().translation.max, 1e-9);
    // SE(3) on the scaled trajectory cannot fit: a test that can fail.
    opt.alignment.method = "se3";
    Result<EvaluationResult> bad = evaluateTrajectory(est, g, nullptr, opt);
    ASSERT_TRUE(bad.ok());
    if (std::fabs(s - 1.0) > 0.1) {
      EXPECT_GT(bad->ate.translation.rmse, 1e-2);
    }
  }
}

TEST(Alignment, FourDofInitialRecoversYawAndTranslation) {
  const Trajectory gt = roomFlightTrajectory(10.0, 50.0, 0);
  for (double yaw : {-3.0, -1.2, 0.0, 0.4, 2.9}) {
    const Eigen::Matrix3d R = rotZ(yaw);
    const Eigen::Vector3d t(1.0, -2.0, 0.5);
    const Trajectory est = transformTrajectory(gt, R, t, 1.0);
    const Alignment a = align4DofInitial(est.front().pose, gt.front().pose);
    EXPECT_NEAR(wrapAngle(a.yaw - yaw), 0.0, 1e-12);
    EXPECT_LT((a.t - t).norm(), 1e-12);
    EXPECT_LT(maxPositionError(a, est, gt), 1e-9);
    // Roll and pitch untouched (H.3 footnote): the aligned rotation equals the truth exactly.
    for (std::size_t i = 0; i < est.size(); i += 50) {
      EXPECT_LT((a.apply(est[i].pose).R() - gt[i].pose.R()).norm(), 1e-12);
    }
  }
}

TEST(Alignment, FourDofInitialTurnsAboutTheVerticalForAnyImuMounting) {
  // An IMU mounted x-up and tilted 23° (EuRoC), the estimate's world frame turned by 1.2 rad and
  // its first attitude 0.5° off in tilt: the alignment removes the heading difference about the
  // world vertical and leaves the tilt error as it is (the ZYX yaw difference would take ~1° of
  // the tilt into the heading).
  const Eigen::Matrix3d R_gt = rotZ(0.7) * Eigen::AngleAxisd(-0.5 * M_PI + 0.4, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Vector3d tilt_axis_world(0.6, 0.8, 0.0);  // horizontal
  const Eigen::Matrix3d R_tilt = Eigen::AngleAxisd(0.5 * M_PI / 180.0, tilt_axis_world).toRotationMatrix();
  Pose gt0(Eigen::Quaterniond(R_gt), Eigen::Vector3d(1.0, 2.0, 1.0));
  Pose est0(Eigen::Quaterniond(rotZ(-1.2) * R_tilt * R_gt), Eigen::Vector3d(-0.3, 0.2, 1.1));
  const Alignment a = align4DofInitial(est0, gt0);
  EXPECT_NEAR(wrapAngle(a.yaw - 1.2), 0.0, 1e-4);
  const Pose al = a.apply(est0);
  const Eigen::Vector3d e = logSO3(Eigen::Matrix3d(al.R().transpose() * gt0.R()));
  const Eigen::Vector3d up = al.R().transpose() * Eigen::Vector3d::UnitZ();
  EXPECT_LT(std::fabs(up.dot(e)), 1e-4);                        // no heading error left
  EXPECT_NEAR(e.norm(), 0.5 * M_PI / 180.0, 1e-5);              // the tilt error stays
  const double zyx = wrapAngle(yawOf(gt0.R()) - yawOf(est0.R()));
  EXPECT_GT(std::fabs(wrapAngle(zyx - 1.2)), 5e-3);  // what the ZYX difference would have taken
  EXPECT_LT((al.p - gt0.p).norm(), 1e-12);
}

TEST(Alignment, FourDofClosedFormRecoversYawAndTranslation) {
  const Trajectory gt = roomFlightTrajectory(10.0, 50.0, 0);
  std::vector<Eigen::Vector3d> pg;
  for (auto& s : gt) pg.push_back(s.pose.p);
  for (double yaw : {-2.5, -0.3, 0.0, 1.0, 3.1}) {
    const Eigen::Vector3d t(-4.0, 0.2, 1.5);
    const Trajectory est = transformTrajectory(gt, rotZ(yaw), t, 1.0);
    std::vector<Eigen::Vector3d> pe;
    for (auto& s : est) pe.push_back(s.pose.p);
    Result<Alignment> a = align4DofPositions(pe, pg);
    ASSERT_TRUE(a.ok());
    EXPECT_NEAR(wrapAngle(a->yaw - yaw), 0.0, 1e-12);
    EXPECT_LT((a->t - t).norm(), 1e-12);
  }
}

/// The cost (H.7) minimized over Δp for a fixed yaw: Δp = p̄_gt − Rz p̄_est (H.12).
double cost4Dof(double yaw, const std::vector<Eigen::Vector3d>& pe, const std::vector<Eigen::Vector3d>& pg) {
  Eigen::Vector3d me = Eigen::Vector3d::Zero(), mg = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < pe.size(); ++i) {
    me += pe[i];
    mg += pg[i];
  }
  me /= static_cast<double>(pe.size());
  mg /= static_cast<double>(pe.size());
  const Eigen::Matrix3d R = rotZ(yaw);
  const Eigen::Vector3d dp = mg - R * me;
  double c = 0.0;
  for (std::size_t i = 0; i < pe.size(); ++i) c += (R * pe[i] + dp - pg[i]).squaredNorm();
  return c;
}

TEST(Alignment, FourDofClosedFormMatchesNumericalMinimization) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  int thesis_formula_worse = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const int count = 5 + trial;
    const double yaw = std::uniform_real_distribution<double>(-M_PI, M_PI)(rng);
    std::vector<Eigen::Vector3d> pe, pg;
    for (int i = 0; i < count; ++i) {
      pe.emplace_back(3 * n(rng), 3 * n(rng), n(rng));
      // Noisy and slightly non-rigid so the optimum has a non-zero residual.
      pg.push_back(rotZ(yaw) * pe.back() + Eigen::Vector3d(1, 2, 3) + 0.3 * Eigen::Vector3d(n(rng), n(rng), n(rng)));
    }
    Result<Alignment> a = align4DofPositions(pe, pg);
    ASSERT_TRUE(a.ok());
    // Generic numerical minimization: dense 1-D scan over yaw, then golden section.
    double best = 0.0, best_cost = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 3600; ++k) {
      const double y = -M_PI + 2 * M_PI * k / 3600.0;
      const double c = cost4Dof(y, pe, pg);
      if (c < best_cost) {
        best_cost = c;
        best = y;
      }
    }
    double lo = best - 2 * M_PI / 3600, hi = best + 2 * M_PI / 3600;
    for (int it = 0; it < 200; ++it) {
      const double m1 = lo + (hi - lo) / 3, m2 = hi - (hi - lo) / 3;
      if (cost4Dof(m1, pe, pg) < cost4Dof(m2, pe, pg)) {
        hi = m2;
      } else {
        lo = m1;
      }
    }
    const double y_num = 0.5 * (lo + hi);
    EXPECT_NEAR(wrapAngle(a->yaw - y_num), 0.0, 1e-6) << "trial " << trial;
    Eigen::Vector3d me = Eigen::Vector3d::Zero(), mg = Eigen::Vector3d::Zero();
    for (int i = 0; i < count; ++i) {
      me += pe[i] / count;
      mg += pg[i] / count;
    }
    EXPECT_LT((a->t - (mg - rotZ(y_num) * me)).norm(), 1e-5);
    EXPECT_LE(cost4Dof(a->yaw, pe, pg), cost4Dof(y_num, pe, pg) + 1e-9);
    // (H.8) as printed, atan2(p12 − p21, p11 − p22), is not the minimizer in general.
    Eigen::Matrix3d P = Eigen::Matrix3d::Zero();
    for (int i = 0; i < count; ++i) P += (pe[i] - me) * (pg[i] - mg).transpose() / count;
    const double yaw_printed = std::atan2(P(0, 1) - P(1, 0), P(0, 0) - P(1, 1));
    if (cost4Dof(yaw_printed, pe, pg) > cost4Dof(a->yaw, pe, pg) + 1e-6) ++thesis_formula_worse;
  }
  EXPECT_GT(thesis_formula_worse, 40);
}

TEST(Alignment, SubsetSelection) {
  std::vector<Timestamp> t;
  for (int i = 0; i < 101; ++i) t.push_back(static_cast<Timestamp>(i) * 100'000'000LL);  // 10 Hz, 10 s
  AlignmentOptions o;
  EXPECT_EQ(selectAlignmentSubset(t, o).size(), 101u);
  o.subset = "first";
  o.first_duration = 2.0;
  const auto f = selectAlignmentSubset(t, o);
  ASSERT_EQ(f.size(), 21u);  // 0.0 .. 2.0 s inclusive
  EXPECT_EQ(f.back(), 20u);
  o.subset = "even";
  o.even_count = 5;
  EXPECT_EQ(selectAlignmentSubset(t, o), (std::vector<std::size_t>{0, 25, 50, 75, 100}));
  o.even_count = 500;
  EXPECT_EQ(selectAlignmentSubset(t, o).size(), 101u);
}

TEST(Alignment, SubsetChangesTheFitAndErrorsAreReported) {
  // Estimate = truth with a yaw drift that grows linearly: aligning on the first second fits
  // the start exactly; aligning on all spreads the error (H.3.2 note).
  const Trajectory gt = roomFlightTrajectory(30.0, 20.0, 0);
  Trajectory est = gt;
  for (std::size_t i = 0; i < est.size(); ++i) {
    const double yaw = 0.002 * static_cast<double>(i);
    est[i].pose.p = rotZ(yaw) * (gt[i].pose.p - gt[0].pose.p) + gt[0].pose.p;
  }
  io::GroundTruth g;
  g.poses = gt;
  EvalOptions opt;
  opt.alignment.method = "se3";
  opt.alignment.subset = "first";
  opt.alignment.first_duration = 1.0;
  Result<EvaluationResult> first = evaluateTrajectory(est, g, nullptr, opt);
  opt.alignment.subset = "all";
  Result<EvaluationResult> all = evaluateTrajectory(est, g, nullptr, opt);
  ASSERT_TRUE(first.ok() && all.ok());
  EXPECT_EQ(first->alignment.num_used, 21u);
  EXPECT_EQ(all->alignment.num_used, gt.size());
  EXPECT_LT(first->series.position_error_norm[5], 1e-2);
  EXPECT_LT(all->ate.translation.rmse, first->ate.translation.rmse);
  // Degenerate inputs give errors, not crashes.
  std::vector<Eigen::Vector3d> one = {Eigen::Vector3d::Zero()};
  EXPECT_FALSE(align4DofPositions(one, one).ok());
  std::vector<Eigen::Vector3d> line = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(2, 0, 0)};
  EXPECT_FALSE(alignUmeyama(line, line, false).ok());
  std::vector<Eigen::Vector3d> same(3, Eigen::Vector3d(1, 1, 1));
  EXPECT_FALSE(align4DofPositions(same, same).ok());
}

}  // namespace
}  // namespace msvio::eval
