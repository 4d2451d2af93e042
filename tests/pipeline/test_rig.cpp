// The estimator on rigs that are not the simulator's default: a camera clock offset, an IMU away
// from the body origin and rotated, and the IMU noise precedence (docs/architecture.md, "Rig").
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <functional>
#include <random>

#include "msvio/core/so3.h"
#include "msvio/eval/evaluate.h"
#include "msvio/io/config.h"
#include "msvio/io/euroc_reader.h"
#include "msvio/io/rig_io.h"
#include "msvio/io/sensor_yaml.h"
#include "msvio/io/trajectory_io.h"
#include "msvio/pipeline/body_output.h"
#include "msvio/pipeline/dataset_runner.h"
#include "msvio/sim/dataset.h"
#include "msvio/sim/scenario.h"
#include "scoped_test_data.h"

namespace msvio {
namespace {

// ---------------------------------------------------------------------------------------------
// IMU → body output: the first-order covariance map of body_output.h against central differences.

/// The tangent difference b ⊟ a of two states in the [δp, δθ, δv, δb_a, δb_ω] convention.
Eigen::Matrix<double, 15, 1> boxminus(const NavState& b, const NavState& a) {
  Eigen::Matrix<double, 15, 1> d;
  d.segment<3>(0) = b.p - a.p;
  d.segment<3>(3) = logQuat(Eigen::Quaterniond(a.q.conjugate() * b.q));
  d.segment<3>(6) = b.v - a.v;
  d.segment<3>(9) = b.b_a - a.b_a;
  d.segment<3>(12) = b.b_w - a.b_w;
  return d;
}

NavState boxplus(const NavState& x, const Eigen::Matrix<double, 15, 1>& d) {
  NavState y = x;
  y.p += d.segment<3>(0);
  y.q = (x.q * expQuat(Eigen::Vector3d(d.segment<3>(3)))).normalized();
  y.v += d.segment<3>(6);
  y.b_a += d.segment<3>(9);
  y.b_w += d.segment<3>(12);
  return y;
}

TEST(ImuToBody, JacobianMatchesCentralDifferences) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n01(0.0, 1.0);
  auto vec = [&](double s) { return Eigen::Vector3d(s * n01(rng), s * n01(rng), s * n01(rng)); };
  for (int trial = 0; trial < 50; ++trial) {
    const Pose T_bi(expQuat(vec(1.0)), vec(0.1));
    Eigen::Matrix3d L_w = Eigen::Matrix3d::Identity() + 0.01 * Eigen::Matrix3d::Random();
    const ImuToBody to_body(T_bi, L_w, false);
    NavState x;
    x.p = vec(2.0);
    x.q = expQuat(vec(1.0));
    x.v = vec(1.0);
    x.b_a = vec(0.05);
    x.b_w = vec(0.01);
    const Eigen::Vector3d gyro = vec(1.0);
    // ω_i depends on the state through b_ω: ω_i = L_ω (ω̂ − b_ω).
    auto f = [&](const NavState& s) { return to_body.apply(s, correctGyro(L_w, gyro, s.b_w)); };
    const NavState y0 = f(x);
    Eigen::Matrix<double, 15, 15> J_num;
    const double h = 1e-6;
    for (int k = 0; k < 15; ++k) {
      Eigen::Matrix<double, 15, 1> e = Eigen::Matrix<double, 15, 1>::Zero();
      e(k) = h;
      J_num.col(k) = (boxminus(f(boxplus(x, e)), y0) - boxminus(f(boxplus(x, -e)), y0)) / (2 * h);
    }
    const auto J = to_body.jacobian(x, correctGyro(L_w, gyro, x.b_w));
    EXPECT_LT((J - J_num).cwiseAbs().maxCoeff(), 1e-7) << "trial " << trial << "\n" << J - J_num;
  }
  // Identity: nothing changes, bit for bit.
  const ImuToBody id(Pose(), Eigen::Matrix3d::Identity(), true);
  NavState x;
  x.p = vec(1.0);
  x.q = expQuat(vec(1.0));
  const NavState y = id.apply(x, vec(1.0));
  EXPECT_EQ(y.q.coeffs(), x.q.coeffs());
  EXPECT_EQ(y.p, x.p);
}

// ---------------------------------------------------------------------------------------------
// IMU noise precedence: the rig's (dataset sensor.yaml), then keys a config file sets.

struct NoiseConfig {
  EstimatorOptions estimator;
  template <class V>
  void visitFields(V& v) {
    v.section("estimator", estimator, "");
  }
};

TEST(ImuNoisePrecedence, DatasetThenExplicitConfigKeys) {
  ImuCalibration calib;
  calib.acc_noise_density = 0.01;
  calib.gyro_noise_density = 0.001;
  calib.acc_random_walk = 0.0004;
  calib.gyro_random_walk = 2e-6;
  Rig rig = Rig::fromCameras({CameraCalibration()});
  rig.imu = calib;
  rig.imu_source = "mav0/imu0/sensor.yaml";
  // No configuration: the dataset's four values.
  {
    auto est = Estimator::create(EstimatorOptions{}, rig);
    ASSERT_TRUE(est.ok()) << est.status().message();
    const ImuOptions& used = (*est)->imuOptions();
    EXPECT_EQ(used.acc_noise_density, 0.01);
    EXPECT_EQ(used.gyro_noise_density, 0.001);
    EXPECT_EQ(used.acc_random_walk, 0.0004);
    EXPECT_EQ(used.gyro_random_walk, 2e-6);
    EXPECT_EQ(used.describeNoise(rig.imu_source),
              "acc_noise_density 0.01 (mav0/imu0/sensor.yaml), gyro_noise_density 0.001 (mav0/imu0/sensor.yaml), "
              "acc_random_walk 0.0004 (mav0/imu0/sensor.yaml), gyro_random_walk 2e-06 (mav0/imu0/sensor.yaml)");
  }
  // A config file that sets one key: that one wins, even when it equals the built-in default;
  // the other three stay the dataset's. Keys of other sections do not count.
  NoiseConfig cfg;
  const std::string yaml =
      "estimator:\n  imu:\n    gyro_noise_density: 0.00016968\n    gravity_magnitude: 9.8\n  init_keyframes: 8\n";
  ASSERT_TRUE(loadOptions(YAML::Load(yaml), cfg, "cfg.yaml").ok());
  EXPECT_TRUE(cfg.estimator.imu.noise_overrides.gyro_noise_density);
  EXPECT_FALSE(cfg.estimator.imu.noise_overrides.acc_noise_density);
  EXPECT_FALSE(cfg.estimator.imu.noise_overrides.acc_random_walk);
  EXPECT_FALSE(cfg.estimator.imu.noise_overrides.gyro_random_walk);
  {
    auto est = Estimator::create(cfg.estimator, rig);
    ASSERT_TRUE(est.ok()) << est.status().message();
    const ImuOptions& used = (*est)->imuOptions();
    EXPECT_EQ(used.gyro_noise_density, 0.00016968);
    EXPECT_EQ(used.acc_noise_density, 0.01);
    EXPECT_EQ(used.gravity_magnitude, 9.8);
    EXPECT_NE(used.describeNoise(rig.imu_source).find("gyro_noise_density 0.00016968 (config)"), std::string::npos);
  }
  // A second file overlaid keeps the first one's overrides and adds its own.
  ASSERT_TRUE(loadOptions(YAML::Load("estimator:\n  imu:\n    acc_random_walk: 0.005\n"), cfg, "b.yaml").ok());
  EXPECT_TRUE(cfg.estimator.imu.noise_overrides.gyro_noise_density);
  EXPECT_TRUE(cfg.estimator.imu.noise_overrides.acc_random_walk);
  // A rejected file changes nothing, overrides included.
  NoiseConfig bad;
  EXPECT_FALSE(loadOptions(YAML::Load("estimator:\n  imu:\n    acc_noise_density: -1\n"), bad, "c.yaml").ok());
  EXPECT_FALSE(bad.estimator.imu.noise_overrides.any());
  // Programmatic override; an unknown name is an error.
  ImuOptions o;
  EXPECT_TRUE(o.overrideNoise("acc_noise_density", 0.02).ok());
  EXPECT_EQ(o.withNoiseFrom(calib).acc_noise_density, 0.02);
  EXPECT_EQ(o.withNoiseFrom(calib).gyro_noise_density, 0.001);
  EXPECT_FALSE(o.overrideNoise("acc_noise", 0.02).ok());
  // No sensor.yaml: the defaults, named as such.
  EXPECT_NE(ImuOptions().describeNoise("").find("acc_noise_density 0.002 (default)"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Simulated flights on modified rigs.

/// Renders a 20 s room flight (cam0 only, no landmark files) with `edit` applied to the scenario.
/// The IMU is noise-free (its constant biases stay): the rigs compared below then measure the
/// same physical motion, so the comparison shows the estimator's handling of the rig and not a
/// different noise realization (with noise, each rig draws its own; seed-to-seed the ATE of this
/// flight varies by ~30 %).
std::string renderFlight(const std::string& name, const std::function<void(sim::Scenario&)>& edit) {
  auto scenario = sim::loadScenario("scenarios/euroc_room.yaml");
  EXPECT_TRUE(scenario.ok()) << scenario.status().message();
  if (!scenario.ok()) return "";
  scenario->opts.duration_s = 20.0;
  scenario->opts.landmarks.enabled = false;
  scenario->opts.imu.noise = false;
  scenario->cameras.resize(1);
  scenario->depth.clear();
  edit(*scenario);
  const std::string dir = std::string(MSVIO_BINARY_DIR) + "/test_data/" + name;
  std::filesystem::remove_all(dir);
  auto stats = sim::writeSimDataset(*scenario, dir);
  EXPECT_TRUE(stats.ok()) << stats.status().message();
  return stats.ok() ? dir : "";
}

struct FlightResult {
  double ate_m = 1e9, ate_deg = 1e9;          // keyframes, 4-DOF aligned
  double imu_ate_m = 1e9, imu_ate_deg = 1e9;  // IMU-rate outputs, same alignment method
  int resets = -1;
  size_t keyframes = 0;
  std::vector<CameraCalibrationEstimate> calibration;  // at the end, body frame
  ImuIntrinsicsEstimate imu_intrinsics;                // at the end
};

FlightResult runFlight(const std::string& dir, const EstimatorOptions& options = {}) {
  FlightResult out;
  auto reader = openEuroc(dir + "/mav0");
  EXPECT_TRUE(reader.ok()) << reader.status().message();
  if (!reader.ok()) return out;
  auto run = runEstimatorOnDataset(*reader, options);
  EXPECT_TRUE(run.ok()) << run.status().message();
  if (!run.ok() || run->keyframes.empty()) return out;
  auto gt = io::readEurocGroundTruth(dir + "/mav0/state_groundtruth_estimate0/data.csv");
  EXPECT_TRUE(gt.ok()) << gt.status().message();
  if (!gt.ok()) return out;
  eval::EvalOptions eo;
  eo.alignment.method = "4dof";
  auto ev = eval::evaluateTrajectory(run->keyframes, *gt, nullptr, eo);
  auto ev_imu = eval::evaluateTrajectory(run->imu_rate, *gt, nullptr, eo);
  EXPECT_TRUE(ev.ok() && ev_imu.ok());
  if (!ev.ok() || !ev_imu.ok()) return out;
  out.ate_m = ev->ate.translation.rmse;
  out.ate_deg = ev->ate.rotation.rmse;
  out.imu_ate_m = ev_imu->ate.translation.rmse;
  out.imu_ate_deg = ev_imu->ate.rotation.rmse;
  out.resets = run->resets;
  out.keyframes = run->keyframes.size();
  out.calibration = run->calibration;
  out.imu_intrinsics = run->imu_intrinsics;
  return out;
}

void print(const char* what, const FlightResult& r) {
  std::printf("%-34s keyframes %4zu resets %d  ATE %.4f m %.3f deg  (IMU rate %.4f m %.3f deg)\n", what, r.keyframes,
              r.resets, r.ate_m, r.ate_deg, r.imu_ate_m, r.imu_ate_deg);
}

// One test (ctest runs tests in parallel processes): the zero-delay, aligned-IMU flight is the
// reference of both parts.
//
// Part 1. A camera that stamps its images 10 ms late relative to the IMU (t_imu = t_cam + 10 ms;
// the simulator writes t_cam = t_imu − offset and the offset into sensor.yaml): with the offset
// applied the flight is as accurate as the zero-delay one; with it withheld (sensor.yaml
// rewritten with 0) every image is paired with the IMU state 10 ms off.
//
// The dataset reader merges camera frames at their IMU-clock time and the estimator applies the
// offset to the stamp, so with the offset known the run is the zero-delay run exactly.
//
// Part 2. The IMU 5 cm from the body origin and turned 90 deg about z (the simulator measures at
// the IMU: lever-arm accelerations, rotated axes, and writes T_BS into imu0/sensor.yaml; its
// biases are turned with it, so that the sensor is the aligned rig's): the estimator works in the
// IMU frame and publishes the body pose, so the accuracy against the body-frame ground truth
// matches the aligned rig's, keyframes and IMU-rate outputs alike. (Publishing the IMU pose
// instead would leave a 90 deg rotation and a 5 cm lever arm in the outputs.)
TEST(RigFlight, CameraTimeOffsetAndImuFrameAreApplied) {
  // The offset as given, not estimated online (whatever the default; estimating it is checked last).
  EstimatorOptions given;
  given.window.calibration.estimate_time_offset = false;
  const std::string base_dir = renderFlight("rig_base", [](sim::Scenario&) {});
  const test::ScopedTestData cleanup_base_dir(base_dir);
  ASSERT_FALSE(base_dir.empty());
  const FlightResult base = runFlight(base_dir, given);
  print("zero-delay, aligned IMU", base);
  EXPECT_EQ(base.resets, 0);

  const std::string dir = renderFlight("rig_delay", [](sim::Scenario& s) { s.cameras[0].time_offset_s = 0.010; });
  const test::ScopedTestData cleanup(dir);
  ASSERT_FALSE(dir.empty());
  const std::string yaml = dir + "/mav0/cam0/sensor.yaml";
  auto calib = readCameraSensorYaml(yaml);
  ASSERT_TRUE(calib.ok()) << calib.status().message();
  ASSERT_EQ(calib->time_offset_ns, 10'000'000);
  const FlightResult with = runFlight(dir, given);
  calib->time_offset_ns = 0;
  ASSERT_TRUE(writeCameraSensorYaml(yaml, *calib).ok());
  const FlightResult without = runFlight(dir, given);
  EstimatorOptions estimating;  // withheld, estimated online (App. E.2)
  estimating.window.calibration.estimate_time_offset = true;
  const FlightResult estimated = runFlight(dir, estimating);
  print("10 ms delay, offset in sensor.yaml", with);
  print("10 ms delay, offset withheld", without);
  print("withheld, estimated online", estimated);
  EXPECT_EQ(with.resets, 0);
  EXPECT_LT(with.ate_m, 1.1 * base.ate_m);
  EXPECT_LT(with.ate_deg, 1.1 * base.ate_deg);
  EXPECT_GT(without.ate_m, 1.5 * with.ate_m);
  EXPECT_LT(estimated.ate_m, without.ate_m);

  const std::string imu_dir = renderFlight("rig_imu_offset", [](sim::Scenario& s) {
    s.opts.imu.p_bi = Eigen::Vector3d(0.05, 0.0, 0.0);
    s.opts.imu.rpy_bi = Eigen::Vector3d(0.0, 0.0, M_PI / 2);
    // The same sensor turned: biases in its own axes, b_i = R_bi^T b_b (R_bi = Rz(90 deg)).
    const Eigen::Matrix3d R_ib = rotZ(M_PI / 2).transpose();
    s.opts.imu.initial_gyro_bias = R_ib * s.opts.imu.initial_gyro_bias;
    s.opts.imu.initial_acc_bias = R_ib * s.opts.imu.initial_acc_bias;
  });
  const test::ScopedTestData cleanup_imu_dir(imu_dir);
  ASSERT_FALSE(imu_dir.empty());
  auto reader = openEuroc(imu_dir + "/mav0");
  ASSERT_TRUE(reader.ok());
  ASSERT_FALSE(rigFromDataset(*reader).imuIsBody());
  const FlightResult off = runFlight(imu_dir, given);
  print("IMU 5 cm off, yawed 90 deg", off);
  EXPECT_EQ(off.resets, 0);
  EXPECT_LT(off.ate_m, 1.1 * base.ate_m);
  EXPECT_LT(off.ate_deg, 1.1 * base.ate_deg);
  EXPECT_LT(off.imu_ate_m, 1.1 * base.imu_ate_m);
  EXPECT_LT(off.imu_ate_deg, 1.1 * base.imu_ate_deg);
}

// Online camera–IMU calibration (App. E) on a flight whose cam0/sensor.yaml is 2 deg, 3 cm and
// 15 ms off the calibration the images were rendered with (the simulator's calibration_error;
// the truth is in cam0/sensor_truth.yaml): estimated, the extrinsic and the time offset move to
// the truth and the flight is far more accurate than with the nominal calibration kept.
TEST(RigFlight, OnlineCalibrationRecoversAMiscalibratedCamera) {
  const std::string dir = renderFlight("rig_miscalibrated", [](sim::Scenario& s) {
    s.opts.duration_s = 30.0;
    sim::CalibrationErrorSpec& e = s.cameras[0].calibration_error;
    e.rotation_deg = 2.0;
    e.rotation_axis = Eigen::Vector3d(1.0, -2.0, 0.5);
    e.translation_m = 0.03;
    e.translation_dir = Eigen::Vector3d(1.0, -1.0, 0.5);
    e.time_offset_s = 0.015;
  });
  const test::ScopedTestData cleanup(dir);
  ASSERT_FALSE(dir.empty());
  auto truth = readCameraSensorYaml(dir + "/mav0/cam0/sensor_truth.yaml");
  ASSERT_TRUE(truth.ok()) << truth.status().message();
  EstimatorOptions calibrating;
  calibrating.window.calibration.estimate_extrinsics = true;
  calibrating.window.calibration.estimate_time_offset = true;
  EstimatorOptions nominal;  // the nominal calibration kept, the time offset too (whatever the default)
  nominal.window.calibration.estimate_time_offset = false;
  const FlightResult fixed = runFlight(dir, nominal);
  const FlightResult online = runFlight(dir, calibrating);
  print("nominal calibration kept", fixed);
  print("calibration estimated online", online);
  ASSERT_EQ(online.calibration.size(), 1u);
  auto errors = [&](const CameraCalibrationEstimate& c) {
    return Eigen::Vector3d(logQuat(truth->T_bc.q.conjugate() * c.T_ic.q).norm() * 180.0 / M_PI,
                           (c.T_ic.p - truth->T_bc.p).norm(), 1e3 * std::abs(c.time_offset_s - toSec(truth->time_offset_ns)));
  };
  const Eigen::Vector3d e0 = errors(fixed.calibration[0]), e1 = errors(online.calibration[0]);
  std::printf("calibration error: nominal %.3f deg / %.4f m / %.2f ms -> estimated %.3f deg / %.4f m / %.2f ms\n",
              e0.x(), e0.y(), e0.z(), e1.x(), e1.y(), e1.z());
  EXPECT_NEAR(e0.x(), 2.0, 1e-6);
  EXPECT_NEAR(e0.y(), 0.03, 1e-6);
  EXPECT_NEAR(e0.z(), 15.0, 1e-6);
  // Measured (session 10): 0.002 deg / 1.0 mm / 0.12 ms left after 30 s; ATE 0.397 m kept,
  // 0.0169 m estimated. Before a track's first observation got a velocity for the time-offset
  // model (docs/backend.md, "Observations without velocity") 5.7 ms of the 15 ms were left and
  // the ATE was 0.162 m: those observations pinned the offset to its past estimates.
  EXPECT_LT(e1.x(), 0.005);
  EXPECT_LT(e1.y(), 0.0015);
  EXPECT_LT(e1.z(), 0.2);
  EXPECT_LT(online.ate_m, 1.5 * 0.0169);
  EXPECT_GT(fixed.ate_m, 10.0 * online.ate_m);
}

// Online IMU intrinsics (App. B.3, imu_intrinsics: full) on a flight whose IMU has 1 % scale and
// 0.5° misalignment errors on both sensors (the simulator's imu L_a, L_w; the estimator's nominal
// intrinsics are the identity): estimated, L_a and L_ω move to the truth and the flight is more
// accurate than with the nominal intrinsics kept.
TEST(RigFlight, OnlineImuIntrinsicsRecoverAMiscalibratedImu) {
  const double m = 0.5 * M_PI / 180.0;
  Eigen::Matrix3d L_a, L_w;
  L_a << 1.01, 0, 0, m, 0.99, 0, -m, m, 1.01;
  L_w << 0.99, m, -m, -m, 1.01, m, m, -m, 0.99;
  const std::string dir = renderFlight("rig_imu_intrinsics", [&](sim::Scenario& s) {
    s.opts.duration_s = 30.0;
    s.opts.imu.L_a = L_a;
    s.opts.imu.L_w = L_w;
  });
  const test::ScopedTestData cleanup(dir);
  ASSERT_FALSE(dir.empty());
  EstimatorOptions nominal, estimating;
  nominal.window.calibration.estimate_time_offset = false;  // the offset is exact here
  estimating.window.calibration.estimate_time_offset = false;
  estimating.window.calibration.imu_intrinsics = ImuIntrinsicsEstimation::kFull;
  const FlightResult fixed = runFlight(dir, nominal);
  const FlightResult online = runFlight(dir, estimating);
  print("nominal IMU intrinsics kept", fixed);
  print("IMU intrinsics estimated online", online);
  auto worst = [&](const ImuIntrinsicsEstimate& e) {
    const ImuIntrinsicsVector d = intrinsicsCorrection(e.L_a, e.L_w, L_a, L_w);
    return d.cwiseAbs().maxCoeff();
  };
  const ImuIntrinsicsVector z =
      intrinsicsCorrection(online.imu_intrinsics.L_a, online.imu_intrinsics.L_w, L_a, L_w)
          .cwiseQuotient(online.imu_intrinsics.sigma);
  std::printf(
      "IMU intrinsics: largest entry error nominal %.5f -> estimated %.5f, |error|/sigma at most %.2f\n",
      worst(fixed.imu_intrinsics), worst(online.imu_intrinsics), z.cwiseAbs().maxCoeff());
  EXPECT_NEAR(worst(fixed.imu_intrinsics), 0.01, 1e-12);
  EXPECT_EQ(fixed.imu_intrinsics.sigma.norm(), 0.0);
  EXPECT_EQ(online.resets, 0);
  // Measured (30 s, noise-free IMU with biases): ATE 0.1075 m / 0.894° kept, 0.0088 m / 0.102°
  // estimated; largest entry error 0.0100 -> 0.00125, within 0.65σ.
  EXPECT_LT(worst(online.imu_intrinsics), 0.0025);
  EXPECT_LT(z.cwiseAbs().maxCoeff(), 3.0);
  EXPECT_LT(online.ate_m, 0.2 * fixed.ate_m);
}

}  // namespace
}  // namespace msvio
