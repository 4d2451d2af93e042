// Per-trail information (information_gain.h, thesis 6.15-6.21): the analytic Jacobians against
// central differences, the rank-2 form against the thesis' [u]x form, the Schur complement
// against a dense one, its gauge null space, and the motion extrapolation.
#include <gtest/gtest.h>

#include <random>

#include "msvio/core/so3.h"
#include "msvio/selection/information_gain.h"
#include "msvio/selection/motion_prediction.h"
#include "selection/scene.h"

namespace msvio::selection {
namespace {

using test::randomPose;

/// A random camera and a body pose that sees a random landmark 1-6 m ahead.
struct Geometry {
  PredictionCamera cam;
  Pose T_wb;
  Eigen::Vector3d l;
};
Geometry randomGeometry(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Geometry g;
  g.cam.T_bc = randomPose(rng, 0.1);
  g.T_wb = randomPose(rng, 2.0);
  const Eigen::Vector3d x_c(0.5 * u(rng), 0.4 * u(rng), 3.5 + 2.5 * u(rng));
  g.l = (g.T_wb * g.cam.T_bc) * x_c;
  return g;
}

// ∂r/∂p_k = F_k and ∂r/∂l = −F_k (6.17) against central differences of the residual (6.15),
// with the predicted bearing and its weight held fixed, at 60 random states; both weightings.
TEST(InformationGain, BearingJacobiansMatchCentralDifferences) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 60; ++trial) {
    const Geometry g = randomGeometry(rng);
    InformationOptions io;
    io.weight_by_distance = trial % 2 == 0;
    Eigen::Matrix<double, 2, 3> F;
    ASSERT_TRUE(predictObservation(g.T_wb, g.cam, g.l, io, &F));
    const Eigen::Matrix3d R_wb = g.T_wb.R();
    const Eigen::Vector3d x_c = (g.T_wb * g.cam.T_bc).inverse() * g.l;
    const Eigen::Vector3d u = x_c.normalized();
    const double scale = io.weight_by_distance ? 1.0 / (g.cam.sigma_bearing_rad * x_c.norm()) : 1.0;
    // At the prediction itself the residual is zero (u is the predicted bearing).
    EXPECT_LT(bearingResidual(R_wb, g.T_wb.p, g.cam, u, scale, g.l).norm(), 1e-9 * scale);
    Eigen::Matrix<double, 2, 3> Jp, Jl;
    const double h = 1e-6;
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(i);
      Jp.col(i) = (bearingResidual(R_wb, g.T_wb.p + e, g.cam, u, scale, g.l) -
                   bearingResidual(R_wb, g.T_wb.p - e, g.cam, u, scale, g.l)) /
                  (2 * h);
      Jl.col(i) = (bearingResidual(R_wb, g.T_wb.p, g.cam, u, scale, g.l + e) -
                   bearingResidual(R_wb, g.T_wb.p, g.cam, u, scale, g.l - e)) /
                  (2 * h);
    }
    EXPECT_LT((Jp - F).norm(), 1e-6 * F.norm()) << trial;
    EXPECT_LT((Jl + F).norm(), 1e-6 * F.norm()) << trial;
    // The rank-2 form carries the thesis' information: FᵀF = s² R_wc [u]×ᵀ[u]× R_wcᵀ (6.16).
    const Eigen::Matrix3d R_wc = R_wb * g.cam.T_bc.R();
    const Eigen::Matrix3d thesis = scale * scale * R_wc * skew(u).transpose() * skew(u) * R_wc.transpose();
    EXPECT_LT((F.transpose() * F - thesis).norm(), 1e-9 * thesis.norm()) << trial;
  }
}

TEST(InformationGain, TangentBasisIsOrthonormalAndOrthogonalToTheBearing) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int trial = 0; trial < 100; ++trial) {
    Eigen::Vector3d u(n(rng), n(rng), n(rng));
    if (trial == 0) u = Eigen::Vector3d::UnitZ();
    if (trial == 1) u = -Eigen::Vector3d::UnitX();
    u.normalize();
    const Eigen::Matrix<double, 2, 3> B = tangentBasis(u);
    EXPECT_LT((B * B.transpose() - Eigen::Matrix2d::Identity()).norm(), 1e-12);
    EXPECT_LT((B * u).norm(), 1e-12);
  }
}

// Λ_l (6.21) from the QR null space equals the dense Schur complement of the joint information
// (6.20) built from central-difference Jacobians, and it does not see a common translation of all
// positions (the landmark follows it): the gauge that M_imu (6.3) regularizes.
TEST(InformationGain, TrailInformationIsTheSchurComplementOfTheJointInformation) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int checked = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const int n = 3 + trial % 8;
    PredictionCamera cam;
    cam.T_bc = randomPose(rng, 0.1);
    // Poses along a random line with small rotations; a landmark ahead of the first camera.
    const Pose T0 = randomPose(rng, 1.0);
    const Eigen::Vector3d dir = 0.15 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    std::vector<Pose> T_wb;
    for (int k = 0; k < n; ++k) {
      T_wb.push_back(Pose(T0.q * expQuat(Eigen::Vector3d(0.03 * k * Eigen::Vector3d(u(rng), u(rng), u(rng)))),
                          T0.p + k * dir));
    }
    const Eigen::Vector3d l =
        (T_wb[0] * cam.T_bc) * Eigen::Vector3d(0.2 * u(rng), 0.2 * u(rng), 4.0 + u(rng));
    InformationOptions io;
    io.weight_by_distance = trial % 2 == 1;
    const TrailInformation info = trailInformation(T_wb, cam, l, io);
    ASSERT_EQ(info.U.rows(), 3 * n);
    if (info.visible_keyframes < 2) continue;
    EXPECT_EQ(info.U.cols(), 2 * info.visible_keyframes - 3);
    EXPECT_TRUE(info.U.topRows(info.first_row).isZero(0.0));
    // Dense reference: numeric Jacobians of every visible residual w.r.t. [p_1..p_n, l].
    const int m = info.visible_keyframes;
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(2 * m, 3 * n + 3);
    int row = 0;
    for (int k = 0; k < n; ++k) {
      Eigen::Matrix<double, 2, 3> F;
      if (!predictObservation(T_wb[static_cast<size_t>(k)], cam, l, io, &F)) continue;
      const Eigen::Vector3d x_c = (T_wb[static_cast<size_t>(k)] * cam.T_bc).inverse() * l;
      const double s = io.weight_by_distance ? 1.0 / (cam.sigma_bearing_rad * x_c.norm()) : 1.0;
      const Eigen::Matrix3d R = T_wb[static_cast<size_t>(k)].R();
      const Eigen::Vector3d& p = T_wb[static_cast<size_t>(k)].p;
      const double h = 1e-6;
      for (int i = 0; i < 3; ++i) {
        const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(i);
        J.block<2, 1>(row, TrailInformation::rowOf(k, n) + i) =
            (bearingResidual(R, p + e, cam, x_c.normalized(), s, l) -
             bearingResidual(R, p - e, cam, x_c.normalized(), s, l)) /
            (2 * h);
        J.block<2, 1>(row, 3 * n + i) = (bearingResidual(R, p, cam, x_c.normalized(), s, l + e) -
                                         bearingResidual(R, p, cam, x_c.normalized(), s, l - e)) /
                                        (2 * h);
      }
      row += 2;
    }
    const Eigen::MatrixXd A = J.transpose() * J;  // (6.20)
    const Eigen::MatrixXd App = A.topLeftCorner(3 * n, 3 * n);
    const Eigen::MatrixXd Apl = A.topRightCorner(3 * n, 3);
    const Eigen::Matrix3d All = A.bottomRightCorner<3, 3>();
    const Eigen::MatrixXd schur = App - Apl * All.inverse() * Apl.transpose();  // (6.21)
    EXPECT_LT((info.lambda() - schur).norm(), 1e-6 * schur.norm()) << trial;
    Eigen::VectorXd shift(3 * n);
    for (int k = 0; k < n; ++k) shift.segment<3>(3 * k) = Eigen::Vector3d(0.3, -0.2, 0.5);
    EXPECT_LT((info.lambda() * shift).norm(), 1e-9 * schur.norm()) << trial;
    ++checked;
  }
  EXPECT_GT(checked, 40);
}

TEST(InformationGain, UnseenOrSingleViewLandmarksCarryNoInformation) {
  PredictionCamera cam;  // optical axis = body z
  std::vector<Pose> T_wb = test::hallwayPoses(5, 0.0, 0.1, 1.0);
  // Behind the camera in every pose.
  TrailInformation behind = trailInformation(T_wb, cam, Eigen::Vector3d(0, 0, -3), InformationOptions{});
  EXPECT_EQ(behind.visible_keyframes, 0);
  EXPECT_EQ(behind.U.cols(), 0);
  EXPECT_EQ(behind.U.rows(), 15);
  // Seen from the first pose only (the others moved it out of the image).
  std::vector<Pose> far = {Pose(), Pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(50, 0, 0))};
  const TrailInformation one = trailInformation(far, cam, Eigen::Vector3d(0, 0, 3), InformationOptions{});
  EXPECT_EQ(one.visible_keyframes, 1);
  EXPECT_EQ(one.U.cols(), 0);
}

// Known keyframes (the current window's, TrailSelectionOptions::window_keyframes): a trail is
// scored only where it was seen, the keyframes after them where the landmark projects. Masking
// keyframe 1 of five gives the information of the other four, embedded with keyframe 1's rows and
// columns zero; an all-ones mask changes nothing; an all-zero mask over the known keyframes leaves
// the predicted ones only.
TEST(InformationGain, KnownKeyframesAreScoredWhereTheTrailWasSeen) {
  PredictionCamera cam;  // optical axis = body z
  const std::vector<Pose> T_wb = test::hallwayPoses(5, 0.0, 0.1, 1.0);
  const Eigen::Vector3d l(0.2, -0.1, 3.0);
  const std::vector<PredictedView> views = predictedViews(T_wb, cam);
  InformationOptions io;
  const TrailInformation all = trailInformation(views, cam, l, io);
  ASSERT_EQ(all.visible_keyframes, 5);
  const std::vector<char> ones = {1, 1, 1};
  const TrailInformation same = trailInformation(views, cam, l, io, &ones);
  EXPECT_EQ(same.visible_keyframes, 5);
  EXPECT_LT((same.lambda() - all.lambda()).norm(), 1e-12 * all.lambda().norm());

  const std::vector<char> skip1 = {1, 0, 1};
  const TrailInformation masked = trailInformation(views, cam, l, io, &skip1);
  EXPECT_EQ(masked.visible_keyframes, 4);
  const std::vector<Pose> four = {T_wb[0], T_wb[2], T_wb[3], T_wb[4]};
  const Eigen::MatrixXd sub = trailInformation(four, cam, l, io).lambda();  // 12 x 12
  const Eigen::MatrixXd L = masked.lambda();                               // 15 x 15
  ASSERT_EQ(L.rows(), 15);
  const int n = 5;
  const std::vector<int> orig = {0, 2, 3, 4};  // keyframe of each of the four, in time order
  for (int a = 0; a < 4; ++a) {
    for (int b = 0; b < 4; ++b) {
      const Eigen::Matrix3d want = sub.block<3, 3>(TrailInformation::rowOf(a, 4), TrailInformation::rowOf(b, 4));
      const Eigen::Matrix3d got =
          L.block<3, 3>(TrailInformation::rowOf(orig[a], n), TrailInformation::rowOf(orig[b], n));
      EXPECT_LT((got - want).norm(), 1e-9 * sub.norm()) << a << " " << b;
    }
  }
  EXPECT_EQ(L.row(TrailInformation::rowOf(1, n)).norm(), 0.0);
  EXPECT_EQ(L.col(TrailInformation::rowOf(1, n) + 2).norm(), 0.0);

  const std::vector<char> none = {0, 0, 0};
  const TrailInformation future = trailInformation(views, cam, l, io, &none);
  EXPECT_EQ(future.visible_keyframes, 2);  // keyframes 3 and 4
  EXPECT_EQ(future.rows, (std::vector<int>{TrailInformation::rowOf(3, n), TrailInformation::rowOf(4, n)}));
  const std::vector<char> one_known = {0, 0, 1};  // seen once before now: with the two predicted, fixed
  EXPECT_EQ(trailInformation(views, cam, l, io, &one_known).visible_keyframes, 3);
}

// Constant velocity and body rate (motion_prediction.h): the rate between two states, continued,
// lands on the newer state's orientation, and positions advance by v τ.
TEST(MotionPrediction, ConstantVelocityAndRateExtrapolation) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 50; ++trial) {
    NavState a, b;
    a.t_ns = 1'000'000'000;
    b.t_ns = a.t_ns + 100'000'000;
    a.q = randomPose(rng, 1.0).q;
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const Eigen::Vector3d w(u(rng), u(rng), u(rng));  // [rad/s]
    b.q = a.q * expQuat(Eigen::Vector3d(w * 0.1));
    b.p = Eigen::Vector3d(u(rng), u(rng), u(rng));
    b.v = Eigen::Vector3d(u(rng), u(rng), u(rng));
    const Eigen::Vector3d w_est = constantBodyRate(a, b);
    EXPECT_LT((w_est - w).norm(), 1e-9);
    const std::vector<Pose> T =
        extrapolateConstantVelocity(b, w_est, {b.t_ns + 200'000'000, b.t_ns + 500'000'000});
    ASSERT_EQ(T.size(), 2u);
    EXPECT_LT((T[1].p - (b.p + 0.5 * b.v)).norm(), 1e-12);
    EXPECT_LT(Eigen::AngleAxisd(T[0].q.conjugate() * (b.q * expQuat(Eigen::Vector3d(w * 0.2)))).angle(),
              1e-9);
  }
}

}  // namespace
}  // namespace msvio::selection
