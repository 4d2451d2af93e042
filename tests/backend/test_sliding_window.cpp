// System test of the sliding-window estimator with an oracle front-end: an analytic flight,
// landmarks on a shell around it, 1 px observation noise and EuRoC-grade IMU noise. The window
// starts from perturbed ground truth and runs keyframe by keyframe (optimize + marginalize).
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "imu/analytic_trajectory.h"
#include "msvio/backend/covariance.h"
#include "msvio/backend/sliding_window.h"
#include "msvio/core/so3.h"
#include "msvio/eval/alignment.h"

namespace msvio {
namespace {

// EuRoC cam0 intrinsics looking along body x (camera z = body x), small lever arm.
CameraCalibration forwardCamera() {
  CameraCalibration cam;
  Eigen::Matrix3d R_bc;
  R_bc.col(0) = Eigen::Vector3d(0, -1, 0);
  R_bc.col(1) = Eigen::Vector3d(0, 0, -1);
  R_bc.col(2) = Eigen::Vector3d(1, 0, 0);
  cam.T_bc = Pose(Eigen::Quaterniond(R_bc), Eigen::Vector3d(0.05, 0.01, -0.02));
  return cam;
}

/// The analytic trajectory's state at t (biases zero).
NavState trueState(const test::AnalyticTrajectory& traj, double t) {
  NavState x;
  x.t_ns = fromSec(t);
  x.p = traj.p(t);
  x.q = traj.q(t);
  x.v = traj.v(t);
  return x;
}

struct OracleRun {
  double ate_rmse_m = 0.0;
  double max_err_m = 0.0;
  double rot_rmse_deg = 0.0;
  double nees_pos = 0.0;  // average NEES of the latest position
  int keyframes = 0;
  int oldest_marginalizations = 0;
};

OracleRun runOracle(uint32_t seed, double duration_s, double outlier_fraction = 0.0) {
  std::mt19937 rng(seed);
  test::AnalyticTrajectory traj;
  const double kf_dt = 0.1, rate = 200.0;
  const CameraCalibration cam = forwardCamera();
  std::uniform_real_distribution<double> u(-1.0, 1.0), r(3.0, 8.0);
  std::vector<Eigen::Vector3d> landmarks;
  for (int i = 0; i < 1500; ++i) landmarks.push_back(Eigen::Vector3d(u(rng), u(rng), 0.5 * u(rng)).normalized() * r(rng));

  ImuOptions imu_opts;
  const Eigen::Vector3d b_a(0.03, -0.02, 0.05), b_w(0.002, -0.003, 0.001);
  auto samples = traj.samples(0.0, duration_s + 0.1, rate, b_a, b_w);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double noise_scale = std::getenv("MSVIO_TEST_NOISEFREE") ? 0.0 : 1.0;
  for (auto& s : samples) {
    for (int k = 0; k < 3 && noise_scale > 0 && !std::getenv("MSVIO_TEST_IMU_CLEAN"); ++k) {
      s.acc[k] += imu_opts.acc_noise_density * std::sqrt(rate) * n01(rng);
      s.gyro[k] += imu_opts.gyro_noise_density * std::sqrt(rate) * n01(rng);
    }
  }
  const double f = cam.fx;
  auto observe = [&](double t) {
    std::vector<WindowObservation> obs;
    const Pose T_cw = (Pose(traj.q(t), traj.p(t)) * cam.T_bc).inverse();
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    for (size_t id = 0; id < landmarks.size(); ++id) {
      const Eigen::Vector3d pc = T_cw * landmarks[id];
      if (pc.z() < 0.5) continue;
      Eigen::Vector2d xn = pc.head<2>() / pc.z();
      if (std::abs(xn.x()) > 0.7 || std::abs(xn.y()) > 0.45) continue;
      if (!std::getenv("MSVIO_TEST_CAM_CLEAN")) xn += noise_scale * Eigen::Vector2d(n01(rng), n01(rng)) / f;  // 1 px
      // Gross outlier: the observation is replaced by a random point of the image.
      if (unit(rng) < outlier_fraction) xn = Eigen::Vector2d(0.7 * u(rng), 0.45 * u(rng));
      obs.push_back({0, static_cast<int64_t>(id), xn});
    }
    return obs;
  };
  auto truth = [&](double t) {
    NavState x;
    x.t_ns = fromSec(t);
    x.p = traj.p(t);
    x.q = traj.q(t);
    x.v = traj.v(t);
    x.b_a = b_a;
    x.b_w = b_w;
    return x;
  };

  SlidingWindowOptions wo;
  if (const char* it = std::getenv("MSVIO_TEST_ITERS")) wo.max_iterations = std::atoi(it);
  if (const char* px = std::getenv("MSVIO_TEST_PX")) wo.pixel_noise_px = std::atof(px);
  if (std::getenv("MSVIO_TEST_REUSE")) wo.reuse_marginalized_observations = true;
  if (std::getenv("MSVIO_TEST_NO_BIAS_PRIOR")) wo.bias_prior.sigma_acc_bias = 0.0;
  SlidingWindow window(wo, imu_opts, {cam});
  // Initial window: ground truth perturbed (first pose exact: it carries the gauge).
  std::vector<NavState> states;
  std::vector<std::vector<WindowObservation>> obs;
  std::vector<Preintegrator> pre;
  std::normal_distribution<double> perturb(0.0, 1.0);
  for (int k = 0; k <= wo.window_size; ++k) {
    NavState x = truth(k * kf_dt);
    if (k > 0 && (noise_scale > 0 || std::getenv("MSVIO_TEST_PERTURB"))) {
      x.p += 0.02 * Eigen::Vector3d(perturb(rng), perturb(rng), perturb(rng));
      x.v += 0.02 * Eigen::Vector3d(perturb(rng), perturb(rng), perturb(rng));
      x.q = x.q * expQuat(Eigen::Vector3d(0.005 * perturb(rng), 0.005 * perturb(rng), 0.005 * perturb(rng)));
    }
    x.b_a.setZero();
    x.b_w.setZero();
    states.push_back(x);
    obs.push_back(observe(k * kf_dt));
    if (k > 0) {
      pre.push_back(*Preintegrator::fromBuffer(imu_opts, samples, fromSec((k - 1) * kf_dt), fromSec(k * kf_dt),
                                               Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()));
    }
  }
  EXPECT_TRUE(window.initialize(states, obs, std::move(pre), {}).ok());
  OracleRun out;
  std::vector<Eigen::Vector3d> p_est, p_gt;
  std::vector<Eigen::Quaterniond> q_est, q_gt;
  double nees = 0;
  int nees_n = 0;
  const int total = static_cast<int>(duration_s / kf_dt);
  for (int k = wo.window_size; k <= total; ++k) {
    if (k > wo.window_size) {
      const NavState last = window.latest();
      const Timestamp t0 = last.t_ns, t1 = fromSec(k * kf_dt);
      auto p = Preintegrator::fromBuffer(imu_opts, samples, t0, t1, last.b_a, last.b_w);
      EXPECT_TRUE(p.ok());
      // Guess: the previous state propagated with the preintegrated deltas (3.34)-(3.36).
      NavState guess = last;
      const double dt = p->deltaT();
      const Eigen::Vector3d g(0, 0, -imu_opts.gravity_magnitude);
      guess.t_ns = t1;
      guess.p = last.p + last.v * dt + 0.5 * g * dt * dt + last.q * p->delta().alpha;
      guess.v = last.v + g * dt + last.q * p->delta().beta;
      guess.q = (last.q * p->delta().gamma).normalized();
      EXPECT_TRUE(window.addKeyframe(guess, observe(k * kf_dt), std::move(*p)).ok());
    }
    auto summary = window.optimize();
    EXPECT_TRUE(summary.ok()) << summary.status().message();
    const NavState est = window.latest();
    const NavState gt = truth(toSec(est.t_ns));
    const Eigen::Vector3d e = est.p - gt.p;
    p_est.push_back(est.p);
    p_gt.push_back(gt.p);
    q_est.push_back(est.q);
    q_gt.push_back(gt.q);
    out.max_err_m = std::max(out.max_err_m, e.norm());
    if (std::getenv("MSVIO_TEST_VERBOSE")) {
      std::printf("k %d t %.2f |e| %.4f rot %.3f deg |dv| %.4f ba %.3f %.3f %.3f bw %.4f %.4f %.4f rms %.3f px feats %d it %d\n", k,
                  toSec(est.t_ns), e.norm(),
                  logQuat(Eigen::Quaterniond(gt.q.conjugate() * est.q)).norm() * 180 / M_PI, (est.v - gt.v).norm(),
                  est.b_a.x(), est.b_a.y(), est.b_a.z(), est.b_w.x(), est.b_w.y(), est.b_w.z(),
                  summary.ok() ? summary->reprojection_rms_px : -1.0, summary.ok() ? summary->num_features : -1,
                  summary.ok() ? summary->iterations : -1);
      if (auto cov = window.latestCovariance(); cov.ok()) {
        std::printf("   sigma p %.4f %.4f %.4f th %.4f %.4f %.4f v %.4f ba %.4f %.4f %.4f\n", std::sqrt((*cov)(0, 0)),
                    std::sqrt((*cov)(1, 1)), std::sqrt((*cov)(2, 2)), std::sqrt((*cov)(3, 3)), std::sqrt((*cov)(4, 4)),
                    std::sqrt((*cov)(5, 5)), std::sqrt((*cov)(6, 6)), std::sqrt((*cov)(9, 9)), std::sqrt((*cov)(10, 10)),
                    std::sqrt((*cov)(11, 11)));
      } else {
        std::printf("   no covariance: %s\n", cov.status().message().c_str());
      }
    }
    if (auto cov = window.latestCovariance(); cov.ok() && k > wo.window_size + 20) {
      nees += e.dot(cov->topLeftCorner<3, 3>().ldlt().solve(e));
      ++nees_n;
    }
    ++out.keyframes;
    auto m = window.marginalize();
    EXPECT_TRUE(m.ok()) << m.status().message();
    if (m.ok() && *m) ++out.oldest_marginalizations;
  }
  // RMSE ATE after 4-DOF alignment over all positions (H.3.2, H.13-H.14).
  const auto al = eval::align4DofPositions(p_est, p_gt);
  EXPECT_TRUE(al.ok());
  double sq = 0, sq_rot = 0;
  for (size_t i = 0; i < p_est.size(); ++i) {
    sq += (al->applyPosition(p_est[i]) - p_gt[i]).squaredNorm();
    const Eigen::Quaterniond q_al(al->R * q_est[i].toRotationMatrix());
    sq_rot += logQuat(Eigen::Quaterniond(q_gt[i].conjugate() * q_al)).squaredNorm();
  }
  out.ate_rmse_m = std::sqrt(sq / p_est.size());
  out.rot_rmse_deg = std::sqrt(sq_rot / p_est.size()) * 180.0 / M_PI;
  out.nees_pos = nees_n > 0 ? nees / nees_n : 0.0;
  return out;
}

// Right after an initialization every trail is anchored in the first keyframe. Marginalizing it
// takes them all into the prior (3.6.4) and leaves the window without one trail — seen on the
// real-IMU hybrid flight as "0 features in the window" 0.2 s after the first initialization.
// min_trails_after_marginalization keeps the longest tracked ones instead (anchor observation
// dropped, not double counted).
int trailsAfterMarginalizingAnInitialWindow(int min_trails) {
  test::AnalyticTrajectory traj;
  const CameraCalibration cam = forwardCamera();
  const ImuOptions imu_opts;
  auto samples = traj.samples(0.0, 1.5, 200.0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0), r(3.0, 8.0);
  std::vector<Eigen::Vector3d> landmarks;
  for (int i = 0; i < 1500; ++i) landmarks.push_back(Eigen::Vector3d(u(rng), u(rng), 0.5 * u(rng)).normalized() * r(rng));
  auto visible = [&](double t, size_t id, Eigen::Vector2d* xn) {
    const Eigen::Vector3d pc = (Pose(traj.q(t), traj.p(t)) * cam.T_bc).inverse() * landmarks[id];
    if (pc.z() < 0.5) return false;
    *xn = pc.head<2>() / pc.z();
    return std::abs(xn->x()) < 0.7 && std::abs(xn->y()) < 0.45;
  };
  SlidingWindowOptions wo;
  wo.keyframe_parallax_px = 0.0;  // always marginalize the oldest
  wo.min_trails_after_marginalization = min_trails;
  SlidingWindow window(wo, imu_opts, {cam});
  // Only features seen in the first keyframe: each trail is anchored there, as after an initialization.
  std::vector<NavState> states;
  std::vector<std::vector<WindowObservation>> obs;
  std::vector<Preintegrator> pre;
  Eigen::Vector2d xn;
  for (int k = 0; k <= wo.window_size + 1; ++k) {
    const double t = 0.1 * k;
    const NavState x = trueState(traj, t);
    states.push_back(x);
    std::vector<WindowObservation> o;
    for (size_t id = 0; id < landmarks.size(); ++id) {
      Eigen::Vector2d x0;
      if (visible(0.0, id, &x0) && visible(t, id, &xn)) o.push_back({0, static_cast<int64_t>(id), xn});
    }
    obs.push_back(std::move(o));
    if (k > 0) {
      pre.push_back(*Preintegrator::fromBuffer(imu_opts, samples, fromSec(t - 0.1), fromSec(t), Eigen::Vector3d::Zero(),
                                               Eigen::Vector3d::Zero()));
    }
  }
  NavState newest = states.back();
  std::vector<WindowObservation> newest_obs = obs.back();
  Preintegrator newest_pre = pre.back();
  states.pop_back();
  obs.pop_back();
  pre.pop_back();
  EXPECT_TRUE(window.initialize(states, obs, std::move(pre), {}).ok());
  EXPECT_TRUE(window.optimize().ok());
  EXPECT_TRUE(window.marginalize().ok());
  EXPECT_TRUE(window.addKeyframe(newest, newest_obs, std::move(newest_pre)).ok());
  auto summary = window.optimize();
  EXPECT_TRUE(summary.ok()) << summary.status().message();
  return summary.ok() ? summary->num_features : -1;
}

TEST(SlidingWindow, MarginalizingTheInitialAnchorKeepsTrailsInTheWindow) {
  const int thesis_rule = trailsAfterMarginalizingAnInitialWindow(0);
  const int kept = trailsAfterMarginalizingAnInitialWindow(20);
  std::printf("trails in the next optimization: %d (thesis rule), %d (min_trails_after_marginalization 20)\n",
              thesis_rule, kept);
  EXPECT_EQ(thesis_rule, 0);
  EXPECT_GE(kept, 20);
}

TEST(SlidingWindow, OracleFlightIsAccurate) {
  for (uint32_t seed : {1u, 2u}) {
    const OracleRun r = runOracle(seed, 20.0);
    std::printf("seed %u: %d keyframes, %d oldest-marginalizations, ATE %.4f m (max %.4f), rot %.3f deg, "
                "position NEES %.2f\n",
                seed, r.keyframes, r.oldest_marginalizations, r.ate_rmse_m, r.max_err_m, r.rot_rmse_deg, r.nees_pos);
    EXPECT_LT(r.ate_rmse_m, 0.05);
    EXPECT_LT(r.rot_rmse_deg, 1.0);
    EXPECT_GT(r.oldest_marginalizations, 10);
  }
}

TEST(SlidingWindow, CauchyLossAbsorbsOutliers) {
  const OracleRun clean = runOracle(5, 20.0, 0.0);
  const OracleRun dirty = runOracle(5, 20.0, 0.10);
  std::printf("clean ATE %.4f m, 10%% outliers ATE %.4f m\n", clean.ate_rmse_m, dirty.ate_rmse_m);
  EXPECT_LT(dirty.ate_rmse_m, std::max(1.5 * clean.ate_rmse_m, clean.ate_rmse_m + 0.01));
}

}  // namespace
}  // namespace msvio

namespace msvio {
namespace {

// Thesis 4.2, Figs. 4.1-4.2: without the gauge prior the window's information matrix has exactly
// four (numerically) zero singular values, whose singular vectors span global translation and
// rotation about gravity; with the prior it has none.
// An 8-keyframe window on the analytic flight with noise-free observations of 800 landmarks.
std::unique_ptr<SlidingWindow> makeSmallWindow(const std::string& landmark_model = "anchored_bearing",
                                               GaugeKeyframe gauge = GaugeKeyframe::kOldest) {
  test::AnalyticTrajectory traj;
  const CameraCalibration cam = forwardCamera();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0), r(3.0, 8.0);
  std::vector<Eigen::Vector3d> landmarks;
  for (int i = 0; i < 800; ++i) landmarks.push_back(Eigen::Vector3d(u(rng), u(rng), 0.5 * u(rng)).normalized() * r(rng));
  ImuOptions imu_opts;
  const auto samples = traj.samples(0.0, 1.2, 200.0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  SlidingWindowOptions wo;
  wo.max_features = 60;
  EXPECT_TRUE(parseEnum(landmark_model, wo.landmark_model));
  wo.gauge.keyframe = gauge;
  auto window = std::make_unique<SlidingWindow>(wo, imu_opts, std::vector<CameraCalibration>{cam});
  std::vector<NavState> states;
  std::vector<std::vector<WindowObservation>> obs;
  std::vector<Preintegrator> pre;
  std::map<int64_t, Eigen::Vector3d> lm;
  for (int k = 0; k < 8; ++k) {
    const double t = 0.1 * k;
    const NavState x = trueState(traj, t);
    states.push_back(x);
    std::vector<WindowObservation> o;
    const Pose T_cw = (Pose(x.q, x.p) * cam.T_bc).inverse();
    for (size_t id = 0; id < landmarks.size(); ++id) {
      const Eigen::Vector3d pc = T_cw * landmarks[id];
      if (pc.z() < 0.5 || std::abs(pc.x() / pc.z()) > 0.7 || std::abs(pc.y() / pc.z()) > 0.45) continue;
      o.push_back({0, static_cast<int64_t>(id), pc.head<2>() / pc.z()});
      lm[static_cast<int64_t>(id)] = landmarks[id];
    }
    obs.push_back(o);
    if (k > 0) {
      pre.push_back(*Preintegrator::fromBuffer(imu_opts, samples, fromSec(0.1 * (k - 1)), fromSec(t),
                                               Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()));
    }
  }
  EXPECT_TRUE(window->initialize(states, obs, std::move(pre), lm).ok());
  return window;
}

TEST(SlidingWindow, GaugeFreedomIsFourDofAndThePriorRemovesIt) {
  const auto window_ptr = makeSmallWindow();
  SlidingWindow& window = *window_ptr;
  double fifth_without = 0.0;
  for (bool with_prior : {false, true}) {
    auto info = window.information(with_prior);
    ASSERT_TRUE(info.ok()) << info.status().message();
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(info->H, Eigen::ComputeFullV);
    const Eigen::VectorXd sv = svd.singularValues();
    const int n = static_cast<int>(sv.size());
    const double rel4 = sv(n - 4) / sv(0), rel5 = sv(n - 5) / sv(0);
    std::printf("%s gauge prior: smallest singular values / largest: %.2e %.2e %.2e %.2e | next %.2e\n",
                with_prior ? "with" : "without", sv(n - 1) / sv(0), sv(n - 2) / sv(0), sv(n - 3) / sv(0), rel4, rel5);
    if (!with_prior) {
      // Four values at round-off level, separated by orders of magnitude from the fifth (the
      // weakest observable direction).
      EXPECT_LT(rel4, 1e-15);
      EXPECT_LT(sv(n - 4) / sv(n - 5), 1e-3);
      fifth_without = sv(n - 5);
      // The null space contains global translation and yaw about world z.
      Eigen::MatrixXd G = Eigen::MatrixXd::Zero(n, 4);
      for (size_t k = 0; k < window.size(); ++k) {
        const NavState x = window.state(k);
        const int o = info->num_landmark_params + 15 * static_cast<int>(k);
        G.block<3, 3>(o, 0).setIdentity();                              // δp = t
        G.block<3, 1>(o, 3) = Eigen::Vector3d::UnitZ().cross(x.p);       // δp = e_z × p δψ
        G.block<3, 1>(o + 3, 3) = x.q.conjugate() * Eigen::Vector3d::UnitZ();  // δθ = R^T e_z δψ
        G.block<3, 1>(o + 6, 3) = Eigen::Vector3d::UnitZ().cross(x.v);   // δv = e_z × v δψ
      }
      // H G = 0: translation and yaw change no residual.
      EXPECT_LT((info->H * G).norm() / (info->H.norm() * G.norm()), 1e-12);
    } else {
      // The prior lifts the four zero directions above the weakest observable one's level.
      EXPECT_GT(sv(n - 1), 0.1 * fifth_without);
    }
  }
}

// The latest-state covariance that optimize() publishes (landmarks eliminated one trail at a
// time, 4.1) equals the newest state's block of the inverse of the full window Hessian, for both
// landmark models.
TEST(SlidingWindow, LatestCovarianceEqualsBlockOfFullInverse) {
  for (const char* model : {"anchored_bearing", "inverse_depth"}) {
    const auto window = makeSmallWindow(model);
    ASSERT_TRUE(window->optimize().ok());
    auto fast = window->latestCovariance();
    ASSERT_TRUE(fast.ok()) << fast.status().message();
    auto info = window->information(true);
    ASSERT_TRUE(info.ok()) << info.status().message();
    const int n = static_cast<int>(info->H.cols());
    const bool one_d = std::string(model) == "inverse_depth";
    EXPECT_EQ(info->num_landmark_params % (one_d ? 1 : 3), 0);
    // Inverse depths are mutually uncoupled (a diagonal block); 3-D landmarks are not: dense.
    auto full = blockCovariance(info->H, n - 15, 15, one_d ? info->num_landmark_params : 0);
    ASSERT_TRUE(full.ok()) << full.status().message();
    const double rel = (*fast - *full).norm() / full->norm();
    std::printf("%s: latest covariance |fast - full| / |full| = %.2e, sigma_p %.2e m\n", model, rel,
                std::sqrt((*full)(0, 0)));
    EXPECT_LT(rel, 1e-6);
  }
}

// The gauge prior's keyframe (GaugePriorOptions::keyframe) decides what the published covariance
// is relative to. With `newest` the first published state (the initial window's newest) is the
// gauge: its position and yaw σ are the prior's, so a first-pose alignment (H.4-H.6) scores the
// covariance in its own frame; with the thesis' `oldest` they also hold the initial window's
// motion relative to an unpublished keyframe (docs/backend.md, "The gauge is the first published
// state").
TEST(SlidingWindow, GaugeOnTheNewestKeyframeMakesTheFirstPublishedCovarianceThePriors) {
  double sigma_p[2] = {0.0, 0.0}, sigma_yaw[2] = {0.0, 0.0};
  for (int i = 0; i < 2; ++i) {
    const auto window = makeSmallWindow("anchored_bearing", i == 0 ? GaugeKeyframe::kNewest : GaugeKeyframe::kOldest);
    ASSERT_TRUE(window->optimize().ok());
    auto cov = window->latestCovariance();
    ASSERT_TRUE(cov.ok()) << cov.status().message();
    // Yaw ψ = atan2(R_10, R_00) (A.40) to first order in the body-frame rotation error δθ, the
    // gauge prior's yaw row (factors/gauge_prior.h).
    const Eigen::Matrix3d R = window->latest().q.toRotationMatrix();
    const Eigen::Vector3d dR10(0.0, -R(1, 2), R(1, 1)), dR00(0.0, -R(0, 2), R(0, 1));
    const Eigen::Vector3d g = (R(0, 0) * dR10 - R(1, 0) * dR00) / (R(0, 0) * R(0, 0) + R(1, 0) * R(1, 0));
    sigma_p[i] = std::sqrt(cov->topLeftCorner<3, 3>().diagonal().maxCoeff());
    sigma_yaw[i] = std::sqrt(g.dot(cov->block<3, 3>(3, 3) * g));
    std::printf("gauge %s: latest sigma_p %.5f m, sigma_yaw %.3e rad\n", i == 0 ? "newest" : "oldest", sigma_p[i],
                sigma_yaw[i]);
  }
  const GaugePriorOptions g;
  EXPECT_NEAR(sigma_p[0], g.sigma_position, 0.02 * g.sigma_position);
  EXPECT_NEAR(sigma_yaw[0], g.sigma_yaw, 0.05 * g.sigma_yaw);
  EXPECT_GT(sigma_p[1], 1.05 * sigma_p[0]);
  EXPECT_GT(sigma_yaw[1], 2.0 * sigma_yaw[0]);
}

}  // namespace
}  // namespace msvio
