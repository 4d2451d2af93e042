// Online camera–IMU calibration in the window (App. E): the calibration priors' Jacobians, the
// native solver against Ceres with calibration blocks (and them inside marginalization priors),
// and recovery of a wrong extrinsic (2°, 3 cm) and an unknown time offset (15 ms) on synthetic
// flights with both solvers.
#include <ceres/autodiff_cost_function.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <limits>
#include <set>
#include <tuple>
#include <random>

#include "backend/jacobian_check.h"
#include "backend/synthetic_window.h"
#include "msvio/backend/factors/calibration_prior.h"
#include "msvio/backend/factors/imu_intrinsics_prior.h"
#include "msvio/backend/sliding_window.h"
#include "msvio/core/so3.h"

namespace msvio {
namespace {

using test::SyntheticFlight;

TEST(CalibrationPrior, JacobiansMatchCentralDifferences) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const Pose mean = test::randomPose(rng, 0.1, 1.0);
    const Pose x(mean.q * expQuat(test::randVec(rng, 0.1)), mean.p + test::randVec(rng, 0.05));
    ExtrinsicPriorFactor f(mean, 0.03, 0.035);
    EXPECT_FACTOR_JACOBIANS(f, nullptr, {test::poseVec(x)}, {BlockManifold::kPose});
    Eigen::Matrix<double, 6, 1> r;
    const std::vector<double> xv = test::poseVec(x);
    const double* params[1] = {xv.data()};
    ASSERT_TRUE(f.Evaluate(params, r.data(), nullptr));
    EXPECT_NEAR(r.head<3>().norm(), (x.p - mean.p).norm() / 0.03, 1e-9);
    EXPECT_NEAR(r.tail<3>().norm(), logQuat(mean.q.conjugate() * x.q).norm() / 0.035, 1e-9);
    TimeOffsetPriorFactor g(0.004, 0.02);
    EXPECT_FACTOR_JACOBIANS(g, nullptr, {{0.004 + 0.001 * trial}}, {BlockManifold::kEuclidean});
  }
}

// Converged options, as test_window_solver's.
SlidingWindowOptions calibratingOptions(WindowSolverType solver, bool extrinsics, bool time_offset,
                                        ImuIntrinsicsEstimation intrinsics = ImuIntrinsicsEstimation::kNone) {
  SlidingWindowOptions wo;
  wo.solver = solver;
  wo.max_iterations = 100;
  wo.function_tolerance = 1e-14;
  wo.parameter_tolerance = 1e-14;
  wo.keyframe_parallax_px = 0.0;  // always marginalize the oldest keyframe
  wo.calibration.estimate_extrinsics = extrinsics;
  wo.calibration.estimate_time_offset = time_offset;
  wo.calibration.imu_intrinsics = intrinsics;
  return wo;
}

double extrinsicAngleDeg(const Pose& a, const Pose& b) { return logQuat(a.q.conjugate() * b.q).norm() * 180.0 / M_PI; }

// A nominal extrinsic 2° and 3 cm off the true one.
Pose wrongExtrinsic(const Pose& truth) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1.0, -2.0, 0.5).normalized();
  return Pose(truth.q * expQuat(axis * (2.0 * M_PI / 180.0)), truth.p + Eigen::Vector3d(0.02, -0.02, 0.01));
}

// The IMU intrinsics prior (B.98): Jacobian, and σ per entry (scale on the diagonals).
TEST(CalibrationPrior, ImuIntrinsicsPriorJacobianAndSigmaLayout) {
  OnlineCalibrationOptions oc;
  oc.prior_acc_scale = 0.01;
  oc.prior_acc_misalignment = 0.002;
  oc.prior_gyro_scale = 0.03;
  oc.prior_gyro_misalignment = 0.004;
  const ImuIntrinsicsVector sigma = intrinsicsPriorSigma(oc);
  Eigen::Matrix3d Sa, Sw;
  applyIntrinsicsCorrection(Eigen::Matrix3d::Zero(), Eigen::Matrix3d::Zero(), sigma, &Sa, &Sw);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(Sa(r, c), c > r ? 0.0 : r == c ? 0.01 : 0.002) << r << c;
      EXPECT_EQ(Sw(r, c), r == c ? 0.03 : 0.004) << r << c;
    }
  }
  std::mt19937 rng(4);
  for (int trial = 0; trial < 20; ++trial) {
    ImuIntrinsicsVector mean, x;
    for (int i = 0; i < kImuIntrinsicsDim; i += 3) {
      mean.segment<3>(i) = test::randVec(rng, 0.01);
      x.segment<3>(i) = test::randVec(rng, 0.01);
    }
    ImuIntrinsicsPriorFactor f(mean, sigma);
    EXPECT_FACTOR_JACOBIANS(f, nullptr, {test::toVec(x)}, {BlockManifold::kEuclidean});
    ImuIntrinsicsVector r;
    const std::vector<double> xv = test::toVec(x);
    const double* params[1] = {xv.data()};
    ASSERT_TRUE(f.Evaluate(params, r.data(), nullptr));
    EXPECT_LT((r - (x - mean).cwiseQuotient(sigma)).norm(), 1e-12);
  }
}

TEST(OnlineCalibration, NativeSolverMatchesCeresWithCalibrationBlocksAndPriors) {
  const SyntheticFlight flight(14, 3, 0.01);
  using I = ImuIntrinsicsEstimation;
  for (const auto& [ext, off, intrinsics] :
       {std::tuple{true, false, I::kNone}, std::tuple{false, true, I::kNone},
        std::tuple{true, true, I::kNone}, std::tuple{false, false, I::kAccScale},
        std::tuple{true, true, I::kAccScale}, std::tuple{false, false, I::kFull},
        std::tuple{true, true, I::kFull}}) {
    const bool scale = intrinsics == I::kAccScale, full = intrinsics == I::kFull;
    std::unique_ptr<SlidingWindow> w[2];
    const WindowSolverType types[2] = {WindowSolverType::kCeres, WindowSolverType::kNative};
    for (int i = 0; i < 2; ++i) {
      w[i] = std::make_unique<SlidingWindow>(calibratingOptions(types[i], ext, off, intrinsics),
                                             flight.imu_opts, std::vector<CameraCalibration>{flight.cam});
      ASSERT_TRUE(w[i]->setCalibration(0, {wrongExtrinsic(flight.cam.T_bc), 0.0}).ok());
      std::vector<Preintegrator> pre;
      for (size_t k = 1; k < 11; ++k) pre.push_back(flight.preintegration(k));
      ASSERT_TRUE(w[i]->initialize({flight.states.begin(), flight.states.begin() + 11},
                                   {flight.obs.begin(), flight.obs.begin() + 11}, std::move(pre), {})
                      .ok());
      for (size_t k = 11; k <= 13; ++k) {
        const auto o = w[i]->optimize();
        ASSERT_TRUE(o.ok()) << o.status().message();
        auto m = w[i]->marginalize();
        ASSERT_TRUE(m.ok() && *m) << (m.ok() ? "kept the oldest" : m.status().message());
        ASSERT_TRUE(flight.add(*w[i], k).ok());
      }
      EXPECT_FALSE(w[i]->usesGaugePrior());  // the calibration blocks are in the prior now
    }
    const auto sc = w[0]->optimize();
    const auto sn = w[1]->optimize();
    ASSERT_TRUE(sc.ok() && sn.ok());
    const CameraCalibrationEstimate cc = w[0]->calibration(0), cn = w[1]->calibration(0);
    double d = 0.0;
    for (size_t k = 0; k < w[0]->size(); ++k) {
      const NavState a = w[0]->state(k), b = w[1]->state(k);
      d = std::max({d, (a.p - b.p).norm(), (a.v - b.v).norm(), logQuat(a.q.conjugate() * b.q).norm()});
    }
    const double dcov = (*w[1]->latestCovariance() - *w[0]->latestCovariance()).norm() / w[0]->latestCovariance()->norm();
    const double dscale = (w[0]->accScale() - w[1]->accScale()).norm();
    EXPECT_LT(dscale, 1e-8);
    // The calibration σ of both solvers agree, and exist exactly for the estimated parts.
    const Eigen::Matrix<double, 7, 1> sc_sigma = cc.sigma, sn_sigma = cn.sigma;
    for (int i = 0; i < 7; ++i) {
      const bool estimated = i < 6 ? ext : off;
      EXPECT_EQ(sn_sigma(i) > 0.0, estimated) << i;
      EXPECT_NEAR(sn_sigma(i), sc_sigma(i), 1e-4 * sc_sigma(i) + 1e-15) << i;
    }
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(w[1]->accScaleSigma()(i) > 0.0, scale);
      EXPECT_NEAR(w[1]->accScaleSigma()(i), w[0]->accScaleSigma()(i), 1e-4 * w[0]->accScaleSigma()(i) + 1e-15);
    }
    // The full intrinsics (B.3): values and σ of both solvers agree.
    const ImuIntrinsicsEstimate ic = w[0]->imuIntrinsics(), in = w[1]->imuIntrinsics();
    const double dintr = (ic.L_a - in.L_a).norm() + (ic.L_w - in.L_w).norm();
    EXPECT_LT(dintr, 1e-8);
    for (int i = 0; i < kImuIntrinsicsDim; ++i) {
      EXPECT_EQ(in.sigma(i) > 0.0, full || (scale && i < kAccIntrinsicsDim && (i == 0 || i == 2 || i == 5)))
          << i;
      EXPECT_NEAR(in.sigma(i), ic.sigma(i), 1e-4 * ic.sigma(i) + 1e-15) << i;
    }
    std::printf(
        "intrinsics %s (difference %.2e %.2e), extrinsic %d, offset %d: cost ceres %.10g native %.10g | "
        "states %.2e, extrinsic %.2e m %.2e deg, "
        "offset %.2e s, covariance %.2e\n",
        full    ? "full"
        : scale ? "acc_scale"
                : "none",
        dscale, dintr, ext, off, sc->final_cost, sn->final_cost, d, (cc.T_ic.p - cn.T_ic.p).norm(),
        extrinsicAngleDeg(cc.T_ic, cn.T_ic), std::abs(cc.time_offset_s - cn.time_offset_s), dcov);
    EXPECT_NEAR(sn->final_cost, sc->final_cost, 1e-7 * sc->final_cost);
    EXPECT_LT(d, 1e-6);
    EXPECT_LT((cc.T_ic.p - cn.T_ic.p).norm(), 1e-7);
    EXPECT_LT(extrinsicAngleDeg(cc.T_ic, cn.T_ic), 1e-5);
    EXPECT_LT(std::abs(cc.time_offset_s - cn.time_offset_s), 1e-8);
    EXPECT_LT(dcov, 1e-5);
  }
}

struct Recovery {
  double angle_deg, translation_m, offset_s;
  Eigen::Matrix<double, 7, 1> error;  // [p_est − p_true, Log(q_true⁻¹ q_est), d_est − d_true]
  Eigen::Matrix<double, 7, 1> sigma;  // the window's σ of the same (CameraCalibrationEstimate::sigma)
};

// Runs a window over the flight from a wrong calibration and reports the final errors.
Recovery recover(const SyntheticFlight& flight, WindowSolverType solver, bool ext, bool off, double true_delay_s,
                 int keyframes) {
  SlidingWindowOptions wo;  // default iterations, as in a run
  wo.solver = solver;
  wo.calibration.estimate_extrinsics = ext;
  wo.calibration.estimate_time_offset = off;
  SlidingWindow w(wo, flight.imu_opts, {flight.cam});
  EXPECT_TRUE(w.setCalibration(0, {ext ? wrongExtrinsic(flight.cam.T_bc) : flight.cam.T_bc, 0.0}).ok());
  std::vector<Preintegrator> pre;
  for (size_t k = 1; k < 10; ++k) pre.push_back(flight.preintegration(k));
  EXPECT_TRUE(w.initialize({flight.states.begin(), flight.states.begin() + 10}, {flight.obs.begin(), flight.obs.begin() + 10},
                           std::move(pre), {})
                  .ok());
  for (int k = 10; k < keyframes; ++k) {
    const auto o = w.optimize();
    EXPECT_TRUE(o.ok()) << o.status().message();
    const auto m = w.marginalize();
    EXPECT_TRUE(m.ok()) << m.status().message();
    // The keyframe is made with the current estimate (E.2.6 step 5); the synthetic flight's
    // keyframe times are the true IMU times, so the estimate only moves the observations.
    EXPECT_TRUE(w.addKeyframe(flight.states[static_cast<size_t>(k)], flight.obs[static_cast<size_t>(k)],
                              flight.preintegration(static_cast<size_t>(k)), 0.0)
                    .ok());
  }
  const auto o = w.optimize();
  EXPECT_TRUE(o.ok()) << o.status().message();
  const CameraCalibrationEstimate c = w.calibration(0);
  Eigen::Matrix<double, 7, 1> e;
  e << c.T_ic.p - flight.cam.T_bc.p, logQuat(flight.cam.T_bc.q.conjugate() * c.T_ic.q), c.time_offset_s - true_delay_s;
  return {extrinsicAngleDeg(c.T_ic, flight.cam.T_bc), (c.T_ic.p - flight.cam.T_bc.p).norm(),
          std::abs(c.time_offset_s - true_delay_s), e, c.sigma};
}

// From 2°, 3 cm and 15 ms off (the figures) on a 15 s flight with roll/pitch excitation.
// Noise-free, the recovery is exact to the time-shift model's first order (E.18); with 1 px of
// noise the translation — the weakly observable part (D.2) — is left at about a centimetre.
TEST(OnlineCalibration, RecoversAWrongExtrinsicAndAnUnknownTimeOffsetWithBothSolvers) {
  const double delay = 0.015;
  const int n = 150;
  const SyntheticFlight exact(n, 5, delay, 0.3, 0.0);
  for (const WindowSolverType solver : {WindowSolverType::kNative, WindowSolverType::kCeres}) {
    const char* name = solver == WindowSolverType::kNative ? "native" : "ceres";
    const Recovery r = recover(exact, solver, true, true, delay, n);
    std::printf("%s, noise-free: start 2.00 deg / 0.030 m / 15.0 ms off -> %.4f deg / %.4f m / %.3f ms\n", name,
                r.angle_deg, r.translation_m, 1e3 * r.offset_s);
    EXPECT_LT(r.angle_deg, 0.005) << name;  // measured 0.0034° / 1.8 mm / 0.003 ms
    EXPECT_LT(r.translation_m, 0.0027) << name;
    EXPECT_LT(r.offset_s, 5e-6) << name;
  }
  const SyntheticFlight noisy(n, 5, delay, 0.3, 1.0);
  const Recovery r = recover(noisy, WindowSolverType::kNative, true, true, delay, n);
  std::printf("native, 1 px noise: -> %.4f deg / %.4f m / %.3f ms\n", r.angle_deg, r.translation_m, 1e3 * r.offset_s);
  EXPECT_LT(r.angle_deg, 0.066);  // measured 0.044° / 12.3 mm / 0.24 ms
  EXPECT_LT(r.translation_m, 0.018);
  EXPECT_LT(r.offset_s, 3.6e-4);
  // The reported σ (full-state output, issue 12) describes that error: each of the 7 components
  // within 3σ (the window's covariance of the calibration blocks, marginal over the window).
  std::printf("native, 1 px noise: error / sigma per component (p xyz, theta xyz, d):");
  for (int i = 0; i < 7; ++i) std::printf(" %+.2f", r.error(i) / r.sigma(i));
  std::printf("\n  sigma: p %.4f %.4f %.4f m, theta %.4f %.4f %.4f deg, d %.3f ms\n", r.sigma(0), r.sigma(1),
              r.sigma(2), r.sigma(3) * 180.0 / M_PI, r.sigma(4) * 180.0 / M_PI, r.sigma(5) * 180.0 / M_PI,
              1e3 * r.sigma(6));
  for (int i = 0; i < 7; ++i) {
    EXPECT_GT(r.sigma(i), 0.0) << i;
    EXPECT_LT(std::abs(r.error(i)), 3.0 * r.sigma(i)) << i;
  }
  // Without estimation the same flight keeps the errors it started with (what the test measures).
  const Recovery fixed = recover(noisy, WindowSolverType::kNative, false, false, delay, n);
  EXPECT_NEAR(fixed.offset_s, delay, 1e-12);
  EXPECT_EQ(fixed.sigma.norm(), 0.0);  // nothing estimated: no σ
}

// A track's first frame has no image-plane velocity (E.16 needs two frames; the pipeline hands
// it over as NaN). Such observations must not be compared at their keyframe's time whatever the
// offset estimate: with zero velocity they pull the estimate back to the value their keyframes
// were placed with. The window gives them the forward difference to the trail's next keyframe
// observation. Here every landmark's first observation lacks its velocity, 15 ms unknown delay.
TEST(OnlineCalibration, FirstObservationsWithoutVelocityDoNotPinTheTimeOffset) {
  const double delay = 0.015;
  const int n = 150;
  const SyntheticFlight exact(n, 5, delay, 0.3, 1.0);
  auto firstWithout = [&](const Eigen::Vector2d& v) {
    SyntheticFlight f = exact;
    std::set<int64_t> seen;
    for (auto& frame : f.obs) {
      for (WindowObservation& o : frame) {
        if (seen.insert(o.feature_id).second) o.velocity = v;
      }
    }
    return f;
  };
  const Eigen::Vector2d nan = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  const Recovery with_exact = recover(exact, WindowSolverType::kNative, false, true, delay, n);
  const Recovery filled = recover(firstWithout(nan), WindowSolverType::kNative, false, true, delay, n);
  const Recovery zero = recover(firstWithout(Eigen::Vector2d::Zero()), WindowSolverType::kNative, false, true, delay, n);
  std::printf("time offset error after 15 s: every velocity exact %.3f ms, first velocities filled %.3f ms "
              "(sigma %.3f ms), first velocities zero %.3f ms\n",
              1e3 * with_exact.offset_s, 1e3 * filled.offset_s, 1e3 * filled.sigma(6), 1e3 * zero.offset_s);
  // Measured: exact 0.155 ms; filled 0.456 ms (σ 0.270 ms: the forward difference over a
  // keyframe interval is a coarser velocity); zero 8.52 ms, i.e. 57 % of the delay left.
  EXPECT_LT(filled.offset_s, 3.0 * filled.sigma(6));
  EXPECT_LT(filled.offset_s, 0.05 * delay);
  EXPECT_GT(zero.offset_s, 10.0 * filled.offset_s);  // the pull this guards against
}

}  // namespace
}  // namespace msvio

namespace msvio {
namespace {

// Runs a window with options `wo` over the first `keyframes` keyframes of the flight (10 to
// initialize, then one optimization and marginalization per keyframe) and optimizes once more.
std::unique_ptr<SlidingWindow> runWindow(const SyntheticFlight& flight, const SlidingWindowOptions& wo,
                                         size_t keyframes) {
  auto w = flight.start(wo, 10);
  for (size_t i = 10; i < keyframes; ++i) {
    EXPECT_TRUE(w->optimize().ok());
    EXPECT_TRUE(w->marginalize().ok());
    EXPECT_TRUE(flight.add(*w, i).ok());
  }
  EXPECT_TRUE(w->optimize().ok());
  return w;
}

// The accelerometer scale (B.3, diagonal of L_a): an IMU that under-reads by 2 %, −1.5 % and 1 %
// per axis (noise-free flight); the window starts from no correction and recovers it.
TEST(OnlineCalibration, RecoversAnAccelerometerScaleWithBothSolvers) {
  SyntheticFlight flight(100, 5, 0.0, 0.3, 0.0);
  const Eigen::Vector3d k(0.02, -0.015, 0.01);
  for (ImuSample& s : flight.imu) s.acc = s.acc.cwiseQuotient(Eigen::Vector3d::Ones() + k);
  for (const WindowSolverType solver : {WindowSolverType::kNative, WindowSolverType::kCeres}) {
    SlidingWindowOptions wo;
    wo.solver = solver;
    wo.calibration.imu_intrinsics = ImuIntrinsicsEstimation::kAccScale;
    const auto w = runWindow(flight, wo, 100);
    const Eigen::Vector3d e = w->accScale() - k;
    std::printf("%s: accelerometer scale %+.4f %+.4f %+.4f (truth %+.4f %+.4f %+.4f), error %.2e\n",
                solver == WindowSolverType::kNative ? "native" : "ceres", w->accScale().x(),
                w->accScale().y(), w->accScale().z(), k.x(), k.y(), k.z(), e.norm());
    EXPECT_LT(e.cwiseAbs().maxCoeff(), 8e-4);  // measured 5.4e-4
  }
}

// Largest scale error (diagonal, [-]) and misalignment error (off-diagonal entries, [deg]) of
// an estimated L against the truth; only the lower triangle when `lower`.
std::pair<double, double> intrinsicsErrors(const Eigen::Matrix3d& L, const Eigen::Matrix3d& truth,
                                           bool lower) {
  double scale = 0.0, misalignment = 0.0;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < (lower ? r + 1 : 3); ++c) {
      const double e = std::abs(L(r, c) - truth(r, c));
      if (r == c) scale = std::max(scale, e);
      if (r != c) misalignment = std::max(misalignment, e * 180.0 / M_PI);
    }
  }
  return {scale, misalignment};
}

// A synthetic flight whose IMU has intrinsics L_a, L_ω: â = L_a⁻¹ f, ω̂ = L_ω⁻¹ ω (zero biases).
SyntheticFlight flightWithIntrinsics(int keyframes, double pixel_noise_px, const Eigen::Matrix3d& L_a,
                                     const Eigen::Matrix3d& L_w) {
  SyntheticFlight flight(keyframes, 5, 0.0, 0.3, pixel_noise_px);
  for (ImuSample& s : flight.imu) {
    s.acc = L_a.inverse() * s.acc;
    s.gyro = L_w.inverse() * s.gyro;
  }
  return flight;
}

// The full B.3 model: an IMU with 1 % scale and 0.5° misalignment on both sensors (20 s flight
// with roll/pitch excitation); the window starts from the identity (the nominal intrinsics).
// Noise-free, both solvers recover L_a and L_ω to the 0.1 % / 0.05° (measured, 20 s:
// L_a 0.057 % / 0.0076°, L_ω 0.021 % / 0.0057°; 10 s: 0.14 % / 0.021°, 0.037 % / 0.029°,
// the error shrinks like 1/T); with 1 px of noise the error is within 3σ of the window's σ.
TEST(OnlineCalibration, RecoversFullImuIntrinsicsWithBothSolvers) {
  const int n = 200;
  const double m = 0.5 * M_PI / 180.0;
  Eigen::Matrix3d L_a, L_w;
  L_a << 1.01, 0, 0, m, 0.99, 0, -m, m, 1.01;
  L_w << 0.99, m, -m, -m, 1.01, m, m, -m, 0.99;
  for (const double noise_px : {0.0, 1.0}) {
    const SyntheticFlight flight = flightWithIntrinsics(n, noise_px, L_a, L_w);
    for (const WindowSolverType solver : {WindowSolverType::kNative, WindowSolverType::kCeres}) {
      if (noise_px > 0.0 && solver == WindowSolverType::kCeres) continue;
      SlidingWindowOptions wo;
      wo.solver = solver;
      wo.calibration.imu_intrinsics = ImuIntrinsicsEstimation::kFull;
      const auto w = runWindow(flight, wo, n);
      const ImuIntrinsicsEstimate est = w->imuIntrinsics();
      const auto [sa, ma] = intrinsicsErrors(est.L_a, L_a, true);
      const auto [sw, mw] = intrinsicsErrors(est.L_w, L_w, false);
      const ImuIntrinsicsVector e = intrinsicsCorrection(est.L_a, est.L_w, L_a, L_w);
      const double worst_sigmas = e.cwiseQuotient(est.sigma).cwiseAbs().maxCoeff();
      std::printf(
          "%s, %.0f px: from 1 %% / 0.5 deg off -> L_a scale %.3f %%, misalignment %.4f deg; L_w scale "
          "%.3f %%, misalignment %.4f deg; |error|/sigma at most %.2f\n",
          solver == WindowSolverType::kNative ? "native" : "ceres", noise_px, 100 * sa, ma, 100 * sw, mw,
          worst_sigmas);
      EXPECT_TRUE((est.sigma.array() > 0.0).all());
      EXPECT_LT(worst_sigmas, 3.0);  // measured 0.12 (noise-free), 1.97 (1 px)
      if (noise_px > 0.0) continue;  // 1 px: 0.27 % / 0.11°, 0.17 % / 0.085°
      EXPECT_LT(sa, 1e-3);
      EXPECT_LT(ma, 0.05);
      EXPECT_LT(sw, 1e-3);
      EXPECT_LT(mw, 0.05);
    }
  }
}

}  // namespace
}  // namespace msvio
