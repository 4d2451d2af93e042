#include "msvio/eval/association.h"

#include <cmath>

#include <gtest/gtest.h>

#include "msvio/core/so3.h"

namespace msvio::eval {
namespace {

/// p(t) = (t^2, 2t, 1), yaw(t) = 0.1 t, sampled every h seconds from 0 to 10 s.
io::GroundTruth quadraticTruth(double h) {
  io::GroundTruth g;
  for (double t = 0.0; t <= 10.0 + 1e-9; t += h) {
    g.poses.push_back({fromSec(t), Pose(Eigen::Quaterniond(rotZ(0.1 * t)), Eigen::Vector3d(t * t, 2 * t, 1))});
  }
  g.format = "test";
  return g;
}

Trajectory estimateAt(const std::vector<double>& times) {
  Trajectory e;
  for (double t : times) e.push_back({fromSec(t), Pose()});
  return e;
}

TEST(Association, LinearAndCubicInterpolationErrors) {
  const double h = 0.1;
  const io::GroundTruth g = quadraticTruth(h);
  std::vector<double> times;
  for (int i = 5; i < 95; ++i) times.push_back(i * h + 0.5 * h);  // midpoints
  AssociationOptions o;
  Result<Association> lin = associate(estimateAt(times), g, 0.0, o);
  o.interpolation = "cubic";
  Result<Association> cub = associate(estimateAt(times), g, 0.0, o);
  ASSERT_TRUE(lin.ok() && cub.ok());
  ASSERT_EQ(lin->gt.size(), times.size());
  for (std::size_t i = 0; i < times.size(); ++i) {
    const double t = times[i];
    // Linear interpolation of t^2 at a midpoint overshoots by h^2/4; cubic Hermite with
    // central-difference tangents is exact for a quadratic on a uniform grid.
    EXPECT_NEAR(lin->gt[i].pose.p.x() - t * t, h * h / 4, 1e-9);
    EXPECT_NEAR(cub->gt[i].pose.p.x() - t * t, 0.0, 1e-9);
    EXPECT_NEAR(lin->gt[i].pose.p.y(), 2 * t, 1e-9);
    // SLERP of a constant-rate rotation is exact.
    EXPECT_NEAR(yawOf(lin->gt[i].pose.R()), 0.1 * t, 1e-12);
  }
}

TEST(Association, OverlapOnlyAndDroppedCountsReported) {
  io::GroundTruth g = quadraticTruth(0.1);
  // Remove samples in (5.0, 6.0): a 1 s gap.
  Trajectory kept;
  for (const auto& s : g.poses) {
    if (s.t_ns <= fromSec(5.0) + 1000 || s.t_ns >= fromSec(6.0) - 1000) kept.push_back(s);
  }
  g.poses = kept;
  std::vector<double> times;
  for (int i = -20; i <= 120; ++i) times.push_back(i * 0.1 + 0.03);  // -1.97 .. 12.03 s
  AssociationOptions o;
  Result<Association> a = associate(estimateAt(times), g, 0.0, o);
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->dropped_before, 20u);  // -1.97 .. -0.07
  EXPECT_EQ(a->dropped_after, 21u);   // 10.03 .. 12.03
  EXPECT_EQ(a->dropped_gap, 10u);     // 5.03 .. 5.93
  EXPECT_EQ(a->gt.size(), times.size() - 51);
  EXPECT_EQ(a->overlap_begin_ns, 0);
  EXPECT_EQ(a->overlap_end_ns, g.poses.back().t_ns);
  for (std::size_t i = 0; i < a->est.size(); ++i) {
    EXPECT_GE(a->est[i].t_ns, g.poses.front().t_ns);
    EXPECT_LE(a->est[i].t_ns, g.poses.back().t_ns);
    EXPECT_EQ(a->est[i].t_ns, fromSec(times[a->est_index[i]]));
  }
  // A larger allowed gap bridges it.
  o.max_gt_gap = 2.0;
  a = associate(estimateAt(times), g, 0.0, o);
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(a->dropped_gap, 0u);
}

TEST(Association, TimeOffsetShiftsEstimateStamps) {
  const io::GroundTruth g = quadraticTruth(0.1);
  const Trajectory e = estimateAt({1.0, 2.0, 9.9});
  Result<Association> a = associate(e, g, 0.25, AssociationOptions());
  ASSERT_TRUE(a.ok());
  ASSERT_EQ(a->gt.size(), 2u);  // 9.9 + 0.25 is past the end
  EXPECT_EQ(a->dropped_after, 1u);
  EXPECT_EQ(a->est[0].t_ns, fromSec(1.25));
  EXPECT_NEAR(a->gt[1].pose.p.y(), 2 * 2.25, 1e-9);
  // No overlap at all is an error that names both spans.
  Result<Association> none = associate(e, g, 100.0, AssociationOptions());
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.status().message().find("no estimate pose overlaps"), std::string::npos);
}

}  // namespace
}  // namespace msvio::eval
