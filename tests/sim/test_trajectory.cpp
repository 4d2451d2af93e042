// Trajectory representations: derivatives consistent with numeric differentiation, thesis toy
// trajectory equations, waypoint splines (interpolation, stops, C2 continuity).
#include <cmath>
#include <memory>
#include <random>

#include <gtest/gtest.h>

#include "msvio/core/so3.h"
#include "msvio/sim/trajectory.h"

namespace msvio::sim {
namespace {

/// Checks v, a against central differences of p and v; ω against the rotation increment;
/// α against the difference of ω, at 60 seeded random times.
void checkDerivatives(const SimTrajectory& traj, const char* name) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> ut(traj.startTime() + 0.01, traj.endTime() - 0.01);
  const double h = 1e-5;
  for (int i = 0; i < 60; ++i) {
    const double t = ut(rng);
    const KinematicState s = traj.evaluate(t);
    const KinematicState sp = traj.evaluate(t + h);
    const KinematicState sm = traj.evaluate(t - h);
    const Eigen::Vector3d v_num = (sp.T_wb.p - sm.T_wb.p) / (2 * h);
    const Eigen::Vector3d a_num = (sp.v_w - sm.v_w) / (2 * h);
    // R(t+h) = R(t-h) Exp(ω 2h) to second order.
    const Eigen::Vector3d w_num = logQuat(Eigen::Quaterniond(sm.T_wb.q.conjugate() * sp.T_wb.q)) / (2 * h);
    const Eigen::Vector3d al_num = (sp.omega_b - sm.omega_b) / (2 * h);
    EXPECT_LT((s.v_w - v_num).norm(), 1e-6 * (1 + s.v_w.norm())) << name << " t=" << t;
    EXPECT_LT((s.a_w - a_num).norm(), 1e-5 * (1 + s.a_w.norm())) << name << " t=" << t;
    EXPECT_LT((s.omega_b - w_num).norm(), 1e-6 * (1 + s.omega_b.norm())) << name << " t=" << t;
    EXPECT_LT((s.alpha_b - al_num).norm(), 1e-4 * (1 + s.alpha_b.norm())) << name << " t=" << t;
  }
}

TEST(Trajectory, AnalyticDerivativesMatchNumeric) {
  checkDerivatives(*makeToyTrajectory(5.0), "toy");
  checkDerivatives(*makeCircleTrajectory({0, 0, 1}, 0.5, 0.5, 20, true, 0, 0.1, 0.3), "circle");
  checkDerivatives(*makeHoverTrajectory({1, 2, 1}, 0.3, 20, 0.05, 0.05), "hover");
  checkDerivatives(*makeLissajousTrajectory({0, 0, 1.2}, {1.5, 1.5, 0.4}, 0.1, 60, 1.0, 0.15),
                   "lissajous");
}

TEST(Trajectory, VelocityAlignedHarmonicYawIsExact) {
  std::vector<HarmonicChannel> c(6);
  c[0].c1 = 0.7;
  c[0].terms = {{0.3, 0.2, 0.0}};
  c[1].terms = {{0.5, 0.15, 0.3}};
  HarmonicTrajectory traj(c, 0, 10, true, 0.0);
  checkDerivatives(traj, "velocity-aligned");
  for (double t = 0.5; t < 10; t += 0.5) {
    const KinematicState s = traj.evaluate(t);
    const Eigen::Vector3d x_w = s.T_wb.R().col(0);
    const Eigen::Vector3d v = s.v_w.normalized();
    EXPECT_NEAR(x_w.dot(v), 1.0, 1e-12) << t;
  }
}

TEST(Trajectory, ToyTrajectoryFollowsThesisEquations) {
  const auto traj = makeToyTrajectory(5.0);
  for (double t = 0; t <= 5.0; t += 0.37) {
    const KinematicState s = traj->evaluate(t);
    const double w = 2 * M_PI * t / 1.5;
    EXPECT_NEAR((s.T_wb.p - Eigen::Vector3d(std::cos(w), std::sin(w), t + 3)).norm(), 0, 1e-12);
    // R = Rz(ψ) Ry(θ) Rx(φ), eq. 5.11-5.13.
    const double theta = 0.1 * std::sin(2 * M_PI * t / 0.3);
    const double psi = M_PI / 2 + std::sin(w);
    const Eigen::Matrix3d R = rotZ(psi) * Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitY()).toRotationMatrix();
    EXPECT_LT((s.T_wb.R() - R).norm(), 1e-12) << t;
  }
}

TEST(Trajectory, CircleHasRadiusSpeedAndTangentYaw) {
  const auto traj = makeCircleTrajectory({0.2, -0.1, 1.0}, 0.5, 0.4, 30, true);
  for (double t = 0; t < 30; t += 1.3) {
    const KinematicState s = traj->evaluate(t);
    EXPECT_NEAR((s.T_wb.p - Eigen::Vector3d(0.2, -0.1, 1.0)).norm(), 0.5, 1e-12);
    EXPECT_NEAR(s.v_w.norm(), 0.4, 1e-12);
    EXPECT_NEAR(s.a_w.norm(), 0.4 * 0.4 / 0.5, 1e-12);  // centripetal v²/r
    EXPECT_NEAR(s.T_wb.R().col(0).dot(s.v_w / 0.4), 1.0, 1e-12);
    EXPECT_NEAR(s.omega_b.z(), 0.4 / 0.5, 1e-12);
  }
}

TEST(Trajectory, WaypointSplineInterpolatesStopsAndIsC2) {
  std::vector<Waypoint> wps = {{0, {0, 0, 1}, 0, false}, {2, {1, 0, 1.2}, 0, false},
                               {3.5, {2, 1, 1.0}, 0, true}, {5, {1, 2, 1.1}, 0, false},
                               {7, {0, 1, 1.0}, 0, false}};
  for (YawMode mode : {YawMode::kFixed, YawMode::kVelocityAligned}) {
    for (bool tilt : {false, true}) {
      auto r = makeWaypointTrajectory(wps, mode, tilt);
      ASSERT_TRUE(r.ok()) << r.status().message();
      const SimTrajectory& traj = **r;
      checkDerivatives(traj, "spline");
      for (const Waypoint& w : wps) {
        EXPECT_LT((traj.evaluate(w.t).T_wb.p - w.p).norm(), 1e-12);
      }
      // Stops and ends are at rest.
      for (double t : {0.0, 3.5, 7.0}) {
        const KinematicState s = traj.evaluate(t);
        EXPECT_LT(s.v_w.norm(), 1e-12) << t;
        EXPECT_LT(s.a_w.norm(), 1e-12) << t;
      }
      // C2 across interior knots: value, velocity, acceleration and ω continuous.
      for (double tk : {2.0, 3.5, 5.0}) {
        const KinematicState a = traj.evaluate(tk - 1e-9), b = traj.evaluate(tk + 1e-9);
        EXPECT_LT((a.v_w - b.v_w).norm(), 1e-6);
        EXPECT_LT((a.a_w - b.a_w).norm(), 1e-6);
        EXPECT_LT((a.omega_b - b.omega_b).norm(), 1e-6);
      }
      if (tilt) {
        // Multirotor tilt: body z close to the thrust direction a − g at the tilt samples.
        for (double t = 0.5; t < 7; t += 0.05 * 11) {
          const KinematicState s = traj.evaluate(t);
          const Eigen::Vector3d f = (s.a_w - gravityWorld()).normalized();
          EXPECT_GT(s.T_wb.R().col(2).dot(f), std::cos(0.01)) << t;
        }
      }
    }
  }
}

TEST(Trajectory, WaypointErrorsAreReported) {
  auto r = makeWaypointTrajectory({{0, {0, 0, 0}, 0, false}}, YawMode::kFixed, false);
  EXPECT_FALSE(r.ok());
  auto r2 = makeWaypointTrajectory({{0, {0, 0, 0}, 0, false}, {0, {1, 0, 0}, 0, false}},
                                   YawMode::kFixed, false);
  ASSERT_FALSE(r2.ok());
  EXPECT_NE(r2.status().message().find("waypoint 1"), std::string::npos);
}

TEST(Trajectory, SquareStopsAndTakeoffPresets) {
  auto sq = makeWaypointTrajectory(squareStopsWaypoints({0, 0, 1}, 2.0, 2.0, 0.5, 1, 0.0),
                                   YawMode::kFixed, true);
  ASSERT_TRUE(sq.ok());
  const SimTrajectory& s = **sq;
  EXPECT_NEAR(s.endTime(), 4 * 2.5, 1e-12);
  EXPECT_LT((s.evaluate(2.0).T_wb.p - Eigen::Vector3d(2, 0, 1)).norm(), 1e-12);
  // Aggressive: peak acceleration of a 2 m rest-to-rest quintic in 2 s is 10/√3·(2/4) ≈ 2.89 m/s².
  double amax = 0;
  for (double t = 0; t < 2; t += 0.001) amax = std::max(amax, s.evaluate(t).a_w.norm());
  EXPECT_NEAR(amax, 10.0 / std::sqrt(3.0) * 2.0 / 4.0, 1e-3);
  auto th = makeWaypointTrajectory(takeoffHoverLandWaypoints({0, 0, 0.1}, 1.0, 2.0, 3.0, 0.0, 0.0),
                                   YawMode::kFixed, false);
  ASSERT_TRUE(th.ok());
  EXPECT_NEAR((*th)->evaluate(0.5).T_wb.p.z(), 0.1, 1e-12);   // on the ground
  EXPECT_NEAR((*th)->evaluate(4.5).T_wb.p.z(), 1.1, 1e-12);   // hovering
  EXPECT_LT((*th)->evaluate(4.5).v_w.norm(), 1e-12);
}

}  // namespace
}  // namespace msvio::sim
