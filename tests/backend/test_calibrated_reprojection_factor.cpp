// CalibratedReprojectionFactor and TimeShiftedAnchorFactor (online camera–IMU calibration, App. E).
#include <random>

#include <ceres/autodiff_cost_function.h>
#include <ceres/dynamic_autodiff_cost_function.h>
#include <gtest/gtest.h>

#include "backend/jacobian_check.h"
#include "msvio/backend/factors/anchored_reprojection_factor.h"
#include "msvio/backend/factors/calibrated_reprojection_factor.h"
#include "msvio/backend/factors/reprojection_factor.h"
#include "msvio/core/so3.h"

namespace msvio {
namespace {

using test::poseVec;
using test::randomPose;
using test::randVec;

// Autodiff oracle: the same residual written directly from (E.20)-(E.22), every block a parameter.
struct CalibratedTwin {
  Eigen::Vector2d z_j, v_j;
  double d_j;
  Eigen::Matrix2d S;
  template <typename T>
  bool operator()(const T* pose_i, const T* pose_j, const T* lm, const T* T_ic, const T* d, T* res) const {
    using V3 = Eigen::Matrix<T, 3, 1>;
    Eigen::Map<const V3> p_i(pose_i), p_j(pose_j), p_c(T_ic);
    const Eigen::Quaternion<T> q_i = Eigen::Map<const Eigen::Quaternion<T>>(pose_i + 3).normalized();
    const Eigen::Quaternion<T> q_j = Eigen::Map<const Eigen::Quaternion<T>>(pose_j + 3).normalized();
    const Eigen::Quaternion<T> q_c = Eigen::Map<const Eigen::Quaternion<T>>(T_ic + 3).normalized();
    const V3 p_ci(lm[0] / lm[2], lm[1] / lm[2], T(1.0) / lm[2]);
    const V3 p_w = q_i * (q_c * p_ci + p_c) + p_i;
    const V3 a = q_c.conjugate() * (q_j.conjugate() * (p_w - p_j) - p_c);
    const Eigen::Matrix<T, 2, 1> z = z_j.cast<T>() - (d[0] - T(d_j)) * v_j.cast<T>();
    Eigen::Matrix<T, 2, 1> r(a.x() / a.z() - z.x(), a.y() / a.z() - z.y());
    Eigen::Map<Eigen::Matrix<T, 2, 1>>{res} = S.cast<T>() * r;
    return true;
  }
};

// The twin restricted to the blocks a factor carries (the others held at fixed values).
struct RestrictedTwin {
  CalibratedTwin twin;
  CalibrationBlocks blocks;
  std::vector<double> T_ic_fixed;
  double d_fixed;
  template <typename T>
  bool operator()(T const* const* p, T* res) const {
    std::vector<T> Tc(T_ic_fixed.begin(), T_ic_fixed.end());
    T dv(d_fixed);
    int k = 3;
    const T* T_ic = blocks.extrinsic ? p[k++] : Tc.data();
    const T* d = blocks.time_offset ? p[k++] : &dv;
    return twin(p[0], p[1], p[2], T_ic, d, res);
  }
};

struct Case {
  std::vector<std::vector<double>> x;  // pose_i, pose_j, λ, T_ic, d
  Eigen::Vector2d z_j, v_j;
  double d_j;
};

Case makeCase(std::mt19937& rng) {
  for (;;) {
    const Pose T_ic = randomPose(rng, 0.1, 0.3);
    const Pose T_wi = randomPose(rng, 2.0, 3.0);
    const Pose T_wj(T_wi.q * expQuat(randVec(rng, 0.2)), T_wi.p + randVec(rng, 0.5));
    std::uniform_real_distribution<double> depth(2.0, 8.0), u(-1.0, 1.0);
    const Eigen::Vector3d p_ci(0.15 * u(rng), 0.1 * u(rng), 1.0);
    const double dep = depth(rng);
    const Eigen::Vector3d p_cj = (T_wj * T_ic).inverse() * (T_wi * (T_ic * (p_ci * dep)));
    if (p_cj.z() < 0.5) continue;
    Case c;
    c.z_j = p_cj.head<2>() / p_cj.z();
    c.v_j = Eigen::Vector2d(0.4 * u(rng), 0.4 * u(rng));
    c.d_j = 0.01 * u(rng);
    // Landmark, extrinsic and offset estimates off the truth (the residual is visibly non-zero).
    const Pose T_ic_est(T_ic.q * expQuat(randVec(rng, 0.02)), T_ic.p + randVec(rng, 0.01));
    c.x = {poseVec(T_wi), poseVec(T_wj), {p_ci.x() + 0.004, p_ci.y() - 0.003, 1.0 / (1.05 * dep)},
           poseVec(T_ic_est), {c.d_j + 0.008 * u(rng)}};
    return c;
  }
}

TEST(CalibratedReprojectionFactor, JacobiansMatchAutodiffAndCentralDifferencesForEveryBlockChoice) {
  std::mt19937 rng(41);
  const Eigen::Matrix2d S = normalizedPlaneSqrtInfo(1.0, 458.654, 457.296);
  for (int choice = 0; choice < 4; ++choice) {
    const CalibrationBlocks blocks{(choice & 1) != 0, (choice & 2) != 0};
    for (int trial = 0; trial < 30; ++trial) {
      const Case c = makeCase(rng);
      const Pose T_ic_fixed(Eigen::Quaterniond(c.x[3][6], c.x[3][3], c.x[3][4], c.x[3][5]),
                            Eigen::Vector3d(c.x[3][0], c.x[3][1], c.x[3][2]));
      CalibratedReprojectionFactor f(c.z_j, c.v_j, c.d_j, T_ic_fixed, S, blocks);
      std::vector<std::vector<double>> x = {c.x[0], c.x[1], c.x[2]};
      std::vector<BlockManifold> kinds = {BlockManifold::kPose, BlockManifold::kPose, BlockManifold::kEuclidean};
      auto* twin = new RestrictedTwin{{c.z_j, c.v_j, c.d_j, S}, blocks, c.x[3], blocks.time_offset ? 0.0 : c.d_j};
      ceres::DynamicAutoDiffCostFunction<RestrictedTwin> ad(twin);
      for (int b : {7, 7, 3}) ad.AddParameterBlock(b);
      if (blocks.extrinsic) {
        x.push_back(c.x[3]);
        kinds.push_back(BlockManifold::kPose);
        ad.AddParameterBlock(7);
      }
      if (blocks.time_offset) {
        x.push_back(c.x[4]);
        kinds.push_back(BlockManifold::kEuclidean);
        ad.AddParameterBlock(1);
      }
      ad.SetNumResiduals(2);
      ASSERT_EQ(f.parameter_block_sizes(), ad.parameter_block_sizes());
      Eigen::VectorXd r;
      std::vector<Eigen::MatrixXd> J;
      ASSERT_TRUE(test::analyticTangentJacobians(f, x, kinds, &r, &J));
      EXPECT_GT(r.norm(), 0.1);
      EXPECT_FACTOR_JACOBIANS(f, &ad, x, kinds) << "blocks " << choice << " trial " << trial;
    }
  }
}

TEST(CalibratedReprojectionFactor, WithTheOffsetAtItsKeyframeValueIsTheAnchoredFactor) {
  std::mt19937 rng(5);
  const Eigen::Matrix2d S = normalizedPlaneSqrtInfo(1.0, 458.654, 457.296);
  for (int trial = 0; trial < 20; ++trial) {
    const Case c = makeCase(rng);
    const Pose T_ic(Eigen::Quaterniond(c.x[3][6], c.x[3][3], c.x[3][4], c.x[3][5]),
                    Eigen::Vector3d(c.x[3][0], c.x[3][1], c.x[3][2]));
    CalibratedReprojectionFactor cal(c.z_j, c.v_j, c.d_j, T_ic, S, {true, true});
    AnchoredReprojectionFactor plain(c.z_j, T_ic, T_ic, S);
    const std::vector<double> d_at_keyframe = {c.d_j};
    const double* pc[5] = {c.x[0].data(), c.x[1].data(), c.x[2].data(), c.x[3].data(), d_at_keyframe.data()};
    const double* pp[3] = {c.x[0].data(), c.x[1].data(), c.x[2].data()};
    Eigen::Vector2d rc, rp;
    ASSERT_TRUE(cal.Evaluate(pc, rc.data(), nullptr));
    ASSERT_TRUE(plain.Evaluate(pp, rp.data(), nullptr));
    EXPECT_LT((rc - rp).norm(), 1e-12 * std::max(1.0, rp.norm()));
    // A later offset moves the observation against its velocity (E.20).
    const std::vector<double> d_later = {c.d_j + 0.01};
    pc[4] = d_later.data();
    ASSERT_TRUE(cal.Evaluate(pc, rc.data(), nullptr));
    EXPECT_LT((rc - (rp + S * c.v_j * 0.01)).norm(), 1e-12 * std::max(1.0, rp.norm()));
  }
}

struct AnchorTwin {
  Eigen::Vector2d h_i, v_i;
  double d_i;
  Eigen::Matrix2d S;
  template <typename T>
  bool operator()(const T* lm, const T* d, T* res) const {
    const Eigen::Matrix<T, 2, 1> h = h_i.cast<T>() - (d[0] - T(d_i)) * v_i.cast<T>();
    Eigen::Map<Eigen::Matrix<T, 2, 1>>{res} = S.cast<T>() * Eigen::Matrix<T, 2, 1>(lm[0] - h.x(), lm[1] - h.y());
    return true;
  }
};

TEST(TimeShiftedAnchorFactor, JacobiansMatchAutodiffAndReduceToTheAnchorObservation) {
  std::mt19937 rng(9);
  const Eigen::Matrix2d S = normalizedPlaneSqrtInfo(1.0, 458.654, 457.296);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector2d h = randVec(rng, 0.2).head<2>(), v = randVec(rng, 0.5).head<2>();
    const double d_i = 0.004 * trial;
    TimeShiftedAnchorFactor f(h, v, d_i, S);
    ceres::AutoDiffCostFunction<AnchorTwin, 2, 3, 1> ad(new AnchorTwin{h, v, d_i, S});
    const std::vector<std::vector<double>> x = {{h.x() + 0.003, h.y() - 0.002, 0.3}, {d_i - 0.007}};
    EXPECT_FACTOR_JACOBIANS(f, &ad, x, {BlockManifold::kEuclidean, BlockManifold::kEuclidean});
    AnchorObservationFactor plain(h, S);
    const std::vector<double> at_keyframe = {d_i};
    const double* pf[2] = {x[0].data(), at_keyframe.data()};
    const double* pp[1] = {x[0].data()};
    Eigen::Vector2d rf, rp;
    ASSERT_TRUE(f.Evaluate(pf, rf.data(), nullptr));
    ASSERT_TRUE(plain.Evaluate(pp, rp.data(), nullptr));
    EXPECT_LT((rf - rp).norm(), 1e-15);
  }
}

}  // namespace
}  // namespace msvio
