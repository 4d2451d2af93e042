// InterpolatedReprojectionFactor (thesis App. F): Jacobians against central differences and an
// autodiff twin written independently (Ceres' rotation.h instead of the project's SO(3) maps),
// for every way the anchor and the observer can share keyframe blocks, inside and outside the
// bracket (extrapolation), with both landmark models.
#include <random>

#include <ceres/dynamic_autodiff_cost_function.h>
#include <ceres/rotation.h>
#include <gtest/gtest.h>

#include "backend/jacobian_check.h"
#include "msvio/backend/factors/anchored_reprojection_factor.h"
#include "msvio/backend/factors/interpolated_reprojection_factor.h"
#include "msvio/backend/factors/reprojection_factor.h"
#include "msvio/core/so3.h"

namespace msvio {
namespace {

using test::poseVec;
using test::randomPose;
using test::randVec;

// Autodiff oracle: the pose at λ between blocks a and b as q_a ⊗ Exp(λ Log(q_a⁻¹ ⊗ q_b)) with
// Ceres' angle-axis conversions (w-first quaternions), then (3.136)-(3.142).
struct InterpolatedTwin {
  int num_poses;
  PoseInterpolation anchor, observer;
  int landmark_dim;
  Eigen::Vector2d h_i, z_j;
  Pose T_bci, T_bcj;
  Eigen::Matrix2d S;

  template <typename T>
  static void pose(T const* const* x, const PoseInterpolation& s, Eigen::Matrix<T, 3, 1>& p, T q[4]) {
    const T* a = x[s.a];
    const T qa[4] = {a[6], a[3], a[4], a[5]};  // w x y z
    T na = ceres::sqrt(qa[0] * qa[0] + qa[1] * qa[1] + qa[2] * qa[2] + qa[3] * qa[3]);
    const T qa_n[4] = {qa[0] / na, qa[1] / na, qa[2] / na, qa[3] / na};
    if (!s.interpolated()) {
      p = Eigen::Matrix<T, 3, 1>(a[0], a[1], a[2]);
      for (int i = 0; i < 4; ++i) q[i] = qa_n[i];
      return;
    }
    const T* b = x[s.b];
    T nb = ceres::sqrt(b[3] * b[3] + b[4] * b[4] + b[5] * b[5] + b[6] * b[6]);
    const T qb_n[4] = {b[6] / nb, b[3] / nb, b[4] / nb, b[5] / nb};
    const T qa_inv[4] = {qa_n[0], -qa_n[1], -qa_n[2], -qa_n[3]};
    T rel[4];
    ceres::QuaternionProduct(qa_inv, qb_n, rel);
    T aa[3];
    ceres::QuaternionToAngleAxis(rel, aa);
    for (T& v : aa) v *= T(s.lambda);
    T step[4];
    ceres::AngleAxisToQuaternion(aa, step);
    ceres::QuaternionProduct(qa_n, step, q);
    const T l(s.lambda);
    p = (T(1) - l) * Eigen::Matrix<T, 3, 1>(a[0], a[1], a[2]) + l * Eigen::Matrix<T, 3, 1>(b[0], b[1], b[2]);
  }

  template <typename T>
  bool operator()(T const* const* x, T* res) const {
    using V3 = Eigen::Matrix<T, 3, 1>;
    const T* lm = x[num_poses];
    const T rho = landmark_dim == 3 ? lm[2] : lm[0];
    const V3 hb = landmark_dim == 3 ? V3(lm[0], lm[1], T(1)) : V3(T(h_i.x()), T(h_i.y()), T(1));
    const V3 p_ci = hb / rho;
    V3 p_i, p_j;
    T q_i[4], q_j[4];
    pose(x, anchor, p_i, q_i);
    pose(x, observer, p_j, q_j);
    const V3 p_bi = T_bci.q.cast<T>() * p_ci + T_bci.p.cast<T>();
    V3 p_w;
    ceres::UnitQuaternionRotatePoint(q_i, p_bi.data(), p_w.data());
    p_w += p_i;
    const V3 d = p_w - p_j;
    const T q_j_inv[4] = {q_j[0], -q_j[1], -q_j[2], -q_j[3]};
    V3 p_bj;
    ceres::UnitQuaternionRotatePoint(q_j_inv, d.data(), p_bj.data());
    const V3 a = T_bcj.q.conjugate().cast<T>() * (p_bj - T_bcj.p.cast<T>());
    Eigen::Matrix<T, 2, 1> r(a.x() / a.z() - T(z_j.x()), a.y() / a.z() - T(z_j.y()));
    Eigen::Map<Eigen::Matrix<T, 2, 1>> out(res);
    out = S.cast<T>() * r;
    return true;
  }
};

struct Layout {
  const char* name;
  int num_poses;
  PoseInterpolation anchor, observer;
};

TEST(InterpolatedReprojectionFactor, JacobiansMatchAutodiffAndCentralDifferences) {
  std::mt19937 rng(41);
  const Eigen::Matrix2d S = normalizedPlaneSqrtInfo(1.0, 458.654, 457.296);
  // Every sharing pattern of (F.16): four distinct blocks; i_b = j_a; one shared bracket with two
  // λ; the anchor at its own keyframe; extrapolation before and after the bracket.
  const std::vector<Layout> layouts = {
      {"four blocks", 4, {0, 1, 0.3}, {2, 3, 0.6}},
      {"i_b = j_a", 3, {0, 1, 0.7}, {1, 2, 0.2}},
      {"same bracket", 2, {0, 1, 0.25}, {0, 1, 0.8}},
      {"anchor at its keyframe", 3, {0, 0, 0.0}, {1, 2, 0.45}},
      {"observer at its keyframe", 3, {0, 1, 0.4}, {2, 2, 0.0}},
      {"extrapolated", 4, {0, 1, -0.35}, {2, 3, 1.4}},
  };
  int tested = 0;
  for (const Layout& L : layouts) {
    for (const int dim : {3, 1}) {
      for (int trial = 0; trial < 12; ++trial) {
        const Pose T_bc = randomPose(rng, 0.1, 0.3);
        const Pose T_bc2 = (trial % 2 == 0) ? T_bc : randomPose(rng, 0.1, 0.3);
        std::vector<Pose> T(static_cast<size_t>(L.num_poses));
        T[0] = randomPose(rng, 2.0, 3.0);
        for (size_t k = 1; k < T.size(); ++k)
          T[k] = Pose(T[k - 1].q * expQuat(randVec(rng, 0.15)), T[k - 1].p + randVec(rng, 0.3));
        std::vector<std::vector<double>> x;
        for (const Pose& P : T) x.push_back(poseVec(P));
        const Pose T_wi = interpolatePose(x[static_cast<size_t>(L.anchor.a)].data(),
                                          x[static_cast<size_t>(L.anchor.b)].data(),
                                          L.anchor.interpolated() ? L.anchor.lambda : 0.0);
        const Pose T_wj = interpolatePose(x[static_cast<size_t>(L.observer.a)].data(),
                                          x[static_cast<size_t>(L.observer.b)].data(),
                                          L.observer.interpolated() ? L.observer.lambda : 0.0);
        const Eigen::Vector3d p_ci(0.3 * (rng() % 100) / 100.0 - 0.15, 0.2 * (rng() % 100) / 100.0 - 0.1, 1.0);
        const double depth = 2.0 + 6.0 * (rng() % 100) / 100.0;
        const Eigen::Vector3d p_cj = (T_wj * T_bc2).inverse() * (T_wi * (T_bc * (p_ci * depth)));
        if (p_cj.z() < 0.5) continue;
        const Eigen::Vector2d z_j = p_cj.head<2>() / p_cj.z();
        const Eigen::Vector2d h_i = p_ci.head<2>();
        // The landmark estimate off the truth (~2 px, 5 % in depth): a visible residual.
        if (dim == 3) {
          x.push_back({p_ci.x() + 0.004, p_ci.y() - 0.003, 1.0 / (1.05 * depth)});
        } else {
          x.push_back({1.0 / (1.05 * depth)});
        }
        std::vector<BlockManifold> kinds(T.size(), BlockManifold::kPose);
        kinds.push_back(BlockManifold::kEuclidean);
        InterpolatedReprojectionFactor f(L.num_poses, L.anchor, L.observer, dim, h_i, z_j, T_bc, T_bc2, S);
        Eigen::VectorXd r;
        std::vector<Eigen::MatrixXd> J;
        ASSERT_TRUE(test::analyticTangentJacobians(f, x, kinds, &r, &J)) << L.name;
        EXPECT_GT(r.norm(), 0.1) << L.name;
        ceres::DynamicAutoDiffCostFunction<InterpolatedTwin, 4> ad(
            new InterpolatedTwin{L.num_poses, L.anchor, L.observer, dim, h_i, z_j, T_bc, T_bc2, S});
        for (int k = 0; k < L.num_poses; ++k) ad.AddParameterBlock(7);
        ad.AddParameterBlock(dim);
        ad.SetNumResiduals(2);
        EXPECT_FACTOR_JACOBIANS(f, &ad, x, kinds) << L.name << ", landmark dim " << dim << ", trial " << trial;
        ++tested;
      }
    }
  }
  EXPECT_GE(tested, 120);
}

TEST(InterpolatedReprojectionFactor, AtTheKeyframesItIsTheKeyframeFactor) {
  // λ = 0 and λ = 1 give the bracket's end poses: the residual and the Jacobians of the used
  // blocks are those of AnchoredReprojectionFactor; the other block gets none.
  std::mt19937 rng(5);
  const Eigen::Matrix2d S = normalizedPlaneSqrtInfo(1.0, 450.0, 450.0);
  const Pose T_bc = randomPose(rng, 0.1, 0.3);
  const Pose T0 = randomPose(rng, 1.0, 1.0);
  const Pose T1(T0.q * expQuat(randVec(rng, 0.1)), T0.p + randVec(rng, 0.3));
  const Pose T2(T1.q * expQuat(randVec(rng, 0.1)), T1.p + randVec(rng, 0.3));
  const std::vector<double> x0 = poseVec(T0), x1 = poseVec(T1), x2 = poseVec(T2);
  const std::vector<double> lm = {0.05, -0.02, 0.25};
  const Eigen::Vector2d z(0.07, -0.01);
  // Anchor at block 0 (λ = 0 of [0, 1]), observer at block 2 (λ = 1 of [1, 2]).
  InterpolatedReprojectionFactor f(3, {0, 1, 0.0}, {1, 2, 1.0}, 3, Eigen::Vector2d::Zero(), z, T_bc, T_bc, S);
  AnchoredReprojectionFactor g(z, T_bc, T_bc, S);
  const std::vector<BlockManifold> kf = {BlockManifold::kPose, BlockManifold::kPose, BlockManifold::kPose,
                                         BlockManifold::kEuclidean};
  const std::vector<BlockManifold> kg = {BlockManifold::kPose, BlockManifold::kPose, BlockManifold::kEuclidean};
  Eigen::VectorXd rf, rg;
  std::vector<Eigen::MatrixXd> Jf, Jg;
  ASSERT_TRUE(test::analyticTangentJacobians(f, {x0, x1, x2, lm}, kf, &rf, &Jf));
  ASSERT_TRUE(test::analyticTangentJacobians(g, {x0, x2, lm}, kg, &rg, &Jg));
  EXPECT_LT((rf - rg).norm(), 1e-12);
  EXPECT_LT((Jf[0] - Jg[0]).norm(), 1e-9 * Jg[0].norm());
  EXPECT_LT(Jf[1].norm(), 1e-9 * Jg[0].norm());
  EXPECT_LT((Jf[2] - Jg[1]).norm(), 1e-9 * Jg[1].norm());
  EXPECT_LT((Jf[3] - Jg[2]).norm(), 1e-9 * Jg[2].norm());
}

TEST(InterpolatedReprojectionFactor, InterpolatesConstantVelocityMotionExactly) {
  // (F.7)-(F.8) hold exactly for constant linear and angular velocity (the method's assumption):
  // the pose at λ of the bracket equals the motion's pose at that time, inside and outside.
  const Eigen::Vector3d v(0.4, -0.2, 0.1), w(0.3, 0.5, -0.8);
  const Pose T0(expQuat(Eigen::Vector3d(0.1, 0.2, 0.3)), Eigen::Vector3d(1, 2, 3));
  auto at = [&](double t) { return Pose(T0.q * expQuat(Eigen::Vector3d(w * t)), T0.p + v * t); };
  const std::vector<double> a = poseVec(at(0.0)), b = poseVec(at(0.1));
  for (const double l : {-0.5, 0.0, 0.37, 1.0, 1.6}) {
    const Pose P = interpolatePose(a.data(), b.data(), l);
    const Pose E = at(0.1 * l);
    EXPECT_LT((P.p - E.p).norm(), 1e-12) << l;
    EXPECT_LT(logQuat(Eigen::Quaterniond(P.q.conjugate() * E.q)).norm(), 1e-12) << l;
  }
}

}  // namespace
}  // namespace msvio
