// A real (small) sliding-window Hessian built from the factors on the analytic trajectory:
// gauge freedom (thesis 4.2, Fig. 4.1-4.2) and latest-state covariance (4.1) on it.
#include <iostream>
#include <random>

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include "imu/analytic_trajectory.h"
#include "msvio/backend/covariance.h"
#include "msvio/backend/factors/gauge_prior.h"
#include "msvio/backend/factors/imu_factor.h"
#include "msvio/backend/factors/reprojection_factor.h"
#include "msvio/backend/manifold.h"
#include "msvio/core/so3.h"

namespace msvio {
namespace {

using test::AnalyticTrajectory;

struct WindowProblem {
  static constexpr int kKeyframes = 6;
  AnalyticTrajectory tr;
  std::vector<std::array<double, 7>> poses;
  std::vector<std::array<double, 9>> sbs;
  std::vector<double> rho;
  std::vector<double> t_kf;
  std::unique_ptr<ceres::Problem> problem;
  std::vector<double*> order;  // evaluation order of the parameter blocks
  int num_depths = 0;

  explicit WindowProblem(bool with_gauge) {
    ceres::Problem::Options popt;
    popt.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem = std::make_unique<ceres::Problem>(popt);
    const Eigen::Vector3d b_a(0.05, -0.02, 0.03), b_w(0.002, -0.001, 0.003);
    ImuOptions opt;
    const auto samples = tr.samples(0.0, 1.0, 200.0, b_a, b_w);
    for (int k = 0; k < kKeyframes; ++k) t_kf.push_back(0.1 + 0.1 * k);
    poses.resize(kKeyframes);
    sbs.resize(kKeyframes);
    for (int k = 0; k < kKeyframes; ++k) {
      const double t = t_kf[k];
      const Eigen::Vector3d p = tr.p(t), v = tr.v(t);
      const Eigen::Quaterniond q = tr.q(t);
      poses[k] = {p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w()};
      sbs[k] = {v.x(), v.y(), v.z(), b_a.x(), b_a.y(), b_a.z(), b_w.x(), b_w.y(), b_w.z()};
    }
    for (int k = 0; k + 1 < kKeyframes; ++k) {
      auto pre = Preintegrator::fromBuffer(opt, samples, fromSec(t_kf[k]), fromSec(t_kf[k + 1]), b_a, b_w);
      EXPECT_TRUE(pre.ok());
      auto f = ImuFactor::create(*pre, tr.g);
      EXPECT_TRUE(f.ok());
      problem->AddResidualBlock(f->release(), nullptr, poses[k].data(), sbs[k].data(), poses[k + 1].data(),
                                sbs[k + 1].data());
    }
    // Landmarks above the trajectory (camera = body frame, looking along body z ≈ world up),
    // anchored in keyframe l % 3.
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> ux(-4.0, 4.0), uz(4.0, 9.0);
    const Pose T_bc;
    const Eigen::Matrix2d S = normalizedPlaneSqrtInfo(1.0, 450.0, 450.0);
    rho.reserve(60);
    std::vector<std::vector<std::pair<int, Eigen::Vector2d>>> obs;
    std::vector<Eigen::Vector3d> lms;
    for (int l = 0; l < 60; ++l) {
      const Eigen::Vector3d pw(ux(rng), ux(rng), uz(rng));
      std::vector<std::pair<int, Eigen::Vector2d>> o;
      for (int k = 0; k < kKeyframes; ++k) {
        const Eigen::Vector3d pc = tr.R(t_kf[k]).transpose() * (pw - tr.p(t_kf[k]));
        if (pc.z() > 0.5 && std::abs(pc.x() / pc.z()) < 1.2 && std::abs(pc.y() / pc.z()) < 1.2) {
          o.emplace_back(k, pc.head<2>() / pc.z());
        }
      }
      if (o.size() < 3) continue;
      obs.push_back(o);
      lms.push_back(pw);
    }
    num_depths = static_cast<int>(obs.size());
    rho.resize(num_depths);
    for (int l = 0; l < num_depths; ++l) {
      const int a = obs[l][0].first;
      const Eigen::Vector3d pc = tr.R(t_kf[a]).transpose() * (lms[l] - tr.p(t_kf[a]));
      rho[l] = 1.0 / pc.z();
      for (size_t m = 1; m < obs[l].size(); ++m) {
        problem->AddResidualBlock(new ReprojectionFactor(obs[l][0].second, obs[l][m].second, T_bc, T_bc, S), nullptr,
                                  poses[a].data(), poses[obs[l][m].first].data(), &rho[l]);
      }
    }
    if (with_gauge) {
      Pose T0(tr.q(t_kf[0]), tr.p(t_kf[0]));
      problem->AddResidualBlock(new GaugePriorFactor(T0, GaugePriorOptions()), nullptr, poses[0].data());
    }
    for (int k = 0; k < kKeyframes; ++k) problem->SetManifold(poses[k].data(), &pose_manifold_);
    // Evaluation order: inverse depths first (uncoupled among themselves), then keyframe states.
    for (auto& r : rho) order.push_back(&r);
    for (int k = 0; k < kKeyframes; ++k) {
      order.push_back(poses[k].data());
      order.push_back(sbs[k].data());
    }
  }

  /// Jacobian (whitened, tangent coordinates) at the truth; the Gauss-Newton Hessian is J^T J.
  Eigen::MatrixXd jacobian(double* cost) const {
    ceres::Problem::EvaluateOptions eo;
    eo.parameter_blocks = order;
    ceres::CRSMatrix crs;
    std::vector<double> res;
    problem->Evaluate(eo, cost, &res, nullptr, &crs);
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
    for (int r = 0; r < crs.num_rows; ++r) {
      for (int i = crs.rows[r]; i < crs.rows[r + 1]; ++i) J(r, crs.cols[i]) = crs.values[i];
    }
    return J;
  }

  /// The 4 gauge directions (global translation, yaw about world z) in tangent coordinates.
  Eigen::MatrixXd gaugeDirections() const {
    const int n = num_depths + 15 * kKeyframes;
    Eigen::MatrixXd N = Eigen::MatrixXd::Zero(n, 4);
    const Eigen::Vector3d ez = Eigen::Vector3d::UnitZ();
    for (int k = 0; k < kKeyframes; ++k) {
      const int o = num_depths + 15 * k;  // [δp δθ | δv δb_a δb_ω]
      N.block<3, 3>(o, 0).setIdentity();
      const Eigen::Matrix3d R = tr.R(t_kf[k]);
      N.block<3, 1>(o, 3) = ez.cross(tr.p(t_kf[k]));
      N.block<3, 1>(o + 3, 3) = R.transpose() * ez;  // R ← Rz(ε) R = R Exp(ε R^T e_z)
      N.block<3, 1>(o + 6, 3) = ez.cross(tr.v(t_kf[k]));
    }
    return N;
  }

  PoseManifold pose_manifold_;
};

// Without the gauge prior the window Hessian has exactly four near-zero singular values whose
// vectors span global position and yaw; with it, none (thesis Fig. 4.1-4.2). The Hessian's
// singular values are the squares of J's; the SVD is taken of J, because J^T J squares the
// condition number (the bias random-walk weights reach 1e11 while the weakest observable
// direction is ~1e-4), which would drown the gauge directions in rounding.
TEST(WindowHessian, GaugeFreedomIsFourDimensionalAndRemovedByGaugePrior) {
  WindowProblem free(false), fixed(true);
  ASSERT_GE(free.num_depths, 30);
  double cost_free = 0.0, cost_fixed = 0.0;
  const Eigen::MatrixXd J = free.jacobian(&cost_free);
  const Eigen::MatrixXd Jg = fixed.jacobian(&cost_fixed);
  EXPECT_LT(cost_free, 1e-3);  // at the truth up to the midpoint integration error
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeThinV);
  const Eigen::VectorXd sv = svd.singularValues().array().square();  // Hessian singular values, descending
  const int n = static_cast<int>(sv.size());
  std::cout << "smallest Hessian singular values without gauge prior: " << sv.tail(6).transpose() << " (largest "
            << sv[0] << ")\n";
  // The four smallest are many orders of magnitude below the fifth smallest.
  EXPECT_LT(sv[n - 4], 1e-8 * sv[n - 5]);
  EXPECT_GT(sv[n - 5], 1e-17 * sv[0]);
  // Their singular vectors span the analytic gauge directions, which J annihilates.
  const Eigen::MatrixXd V4 = svd.matrixV().rightCols(4);
  const Eigen::MatrixXd N = free.gaugeDirections();
  for (int c = 0; c < 4; ++c) {
    const Eigen::VectorXd v = N.col(c).normalized();
    EXPECT_GT((V4.transpose() * v).norm(), 1.0 - 1e-9) << "direction " << c;
    EXPECT_LT((J * v).squaredNorm(), 1e-8 * sv[n - 5]) << "direction " << c;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svdg(Jg, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd svg = svdg.singularValues().array().square();
  std::cout << "smallest Hessian singular values with gauge prior: " << svg.tail(6).transpose() << "\n";
  EXPECT_GT(svg[n - 1], 1e6 * sv[n - 4]);
  EXPECT_GT(svg[n - 1], 0.5 * sv[n - 5]);  // the weakest direction left is a physical one

  // Covariance of the latest motion state from the gauge-fixed window Hessian (4.1) against
  // the reference V Σ^-2 V^T from the SVD of J.
  const Eigen::MatrixXd Hg = Jg.transpose() * Jg;
  auto cov = blockCovariance(Hg, n - 15, 15, fixed.num_depths);
  ASSERT_TRUE(cov.ok()) << cov.status().message();
  const Eigen::MatrixXd Vb = svdg.matrixV().bottomRows(15);
  const Eigen::MatrixXd ref = Vb * svdg.singularValues().array().square().inverse().matrix().asDiagonal() * Vb.transpose();
  const double rel = (*cov - ref).norm() / ref.norm();
  std::cout << "latest-state covariance relative error vs SVD reference: " << rel << "\n";
  // Limited by forming H = J^T J (its condition number is cond(J)², ~1e15 here before scaling):
  // measured 1.9e-5 with the Jacobi scaling in blockCovariance, 2e-2 without it.
  EXPECT_LT(rel, 1e-4);
}

}  // namespace
}  // namespace msvio
