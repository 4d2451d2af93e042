// Realistic errors (issue 12): nominal vs true camera calibration (sensor.yaml differs from
// sensor_truth.yaml by exactly the requested error, and the error changes nothing else), and the
// scenarios/euroc_room_realistic.yaml preset (loads; its accelerometer/gyro residual against the
// truth has the expected RMS).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "msvio/io/sensor_yaml.h"
#include "msvio/sim/dataset.h"

namespace msvio::sim {
namespace {
namespace fs = std::filesystem;

std::string tmpDir(const std::string& name) {
  const fs::path p = fs::path(MSVIO_BINARY_DIR) / "sim_test_tmp" / name;
  fs::remove_all(p);
  return p.string();
}

std::string readAll(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

double angleDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return Eigen::AngleAxisd(a.conjugate() * b).angle() * 180.0 / M_PI;
}

Result<Scenario> preset() {
  return loadScenario(std::string(MSVIO_SOURCE_DIR) + "/scenarios/euroc_room_realistic.yaml");
}

TEST(CalibrationError, NominalDiffersFromTruthByExactlyTheError) {
  CameraSpec cam;
  cam.orientation = "forward";
  cam.p_bc = Eigen::Vector3d(0.01, 0.05, -0.02);
  cam.time_offset_s = -0.003;
  auto truth = cam.calibration(0);
  ASSERT_TRUE(truth.ok());
  // Zero error: the nominal calibration is the true one.
  auto same = cam.nominalCalibration(0, 5);
  ASSERT_TRUE(same.ok());
  EXPECT_EQ(cameraSensorYamlString(*same), cameraSensorYamlString(*truth));

  cam.calibration_error.rotation_deg = 0.5;
  cam.calibration_error.rotation_axis = Eigen::Vector3d(0, 0, 2);  // body z, any length
  cam.calibration_error.translation_m = 0.01;
  cam.calibration_error.translation_dir = Eigen::Vector3d(1, 1, 0);
  cam.calibration_error.time_offset_s = 0.003;
  auto nom = cam.nominalCalibration(0, 5);
  ASSERT_TRUE(nom.ok());
  // R_nom = Exp(θ a) R_true with a in the body frame.
  const Eigen::AngleAxisd err(nom->T_bc.q * truth->T_bc.q.conjugate());
  EXPECT_NEAR(err.angle() * 180 / M_PI, 0.5, 1e-9);
  EXPECT_NEAR(err.axis().z(), 1.0, 1e-9);
  EXPECT_NEAR((nom->T_bc.p - truth->T_bc.p - 0.01 * Eigen::Vector3d(1, 1, 0).normalized()).norm(), 0, 1e-15);
  EXPECT_EQ(nom->time_offset_ns - truth->time_offset_ns, 3'000'000);
  EXPECT_EQ(nom->time_offset_ns, 0);  // -3 ms true + 3 ms error

  // Axis and direction from the seed: random unit vectors, the sizes still exact, other seeds
  // and camera indices other directions.
  cam.calibration_error.rotation_axis.setZero();
  cam.calibration_error.translation_dir.setZero();
  auto r1 = cam.nominalCalibration(0, 1), r2 = cam.nominalCalibration(0, 2);
  auto r3 = cam.nominalCalibration(1, 1);
  ASSERT_TRUE(r1.ok() && r2.ok() && r3.ok());
  for (const auto* r : {&*r1, &*r2}) {
    EXPECT_NEAR(angleDeg(r->T_bc.q, truth->T_bc.q), 0.5, 1e-9);
    EXPECT_NEAR((r->T_bc.p - truth->T_bc.p).norm(), 0.01, 1e-15);
  }
  EXPECT_GT(angleDeg(r1->T_bc.q, r2->T_bc.q), 0.05);
  EXPECT_GT((r1->T_bc.p - r2->T_bc.p).norm(), 1e-3);
  EXPECT_GT((r1->T_bc.p - r3->T_bc.p).norm(), 1e-3);  // cam1's error is not cam0's
}

TEST(CalibrationError, DatasetWritesNominalAndTruthAndChangesNothingElse) {
  auto sc = preset();
  ASSERT_TRUE(sc.ok()) << sc.status().message();
  sc->opts.duration_s = 0.3;
  sc->opts.landmarks.count = 200;
  for (TextureSpec* t : {&sc->opts.scene.floor, &sc->opts.scene.walls, &sc->opts.scene.ceiling,
                         &sc->opts.scene.clutter, &sc->opts.scene.backdrop}) {
    t->size = 256;
  }
  const std::string with = tmpDir("calib_err"), without = tmpDir("calib_noerr");
  ASSERT_TRUE(writeSimDataset(*sc, with).ok());
  Scenario exact = *sc;
  exact.cameras[0].calibration_error = CalibrationErrorSpec();
  ASSERT_TRUE(writeSimDataset(exact, without).ok());

  const fs::path cam = fs::path("mav0") / "cam0";
  auto nominal = readCameraSensorYaml((fs::path(with) / cam / "sensor.yaml").string());
  auto truth = readCameraSensorYaml((fs::path(with) / cam / "sensor_truth.yaml").string());
  ASSERT_TRUE(nominal.ok() && truth.ok());
  auto want_truth = sc->cameras[0].calibration(0);
  ASSERT_TRUE(want_truth.ok());
  EXPECT_EQ(cameraSensorYamlString(*truth), cameraSensorYamlString(*want_truth));  // written exactly
  EXPECT_NEAR(angleDeg(nominal->T_bc.q, truth->T_bc.q), 0.5, 1e-9);
  EXPECT_NEAR((nominal->T_bc.p - truth->T_bc.p).norm(), 0.01, 1e-12);
  EXPECT_EQ(truth->time_offset_ns, -3'000'000);
  EXPECT_EQ(nominal->time_offset_ns, 0);

  // Without the error sensor.yaml is the truth; with it, only sensor.yaml differs: images, IMU,
  // stamps, ground truth and observations come from the true calibration either way.
  EXPECT_EQ(readAll(fs::path(without) / cam / "sensor.yaml"),
            readAll(fs::path(without) / cam / "sensor_truth.yaml"));
  int files = 0;
  for (const auto& e : fs::recursive_directory_iterator(with)) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), with);
    ASSERT_TRUE(fs::exists(fs::path(without) / rel)) << rel;
    const bool same = readAll(e.path()) == readAll(fs::path(without) / rel);
    EXPECT_EQ(same, rel != cam / "sensor.yaml") << rel;
    ++files;
  }
  EXPECT_GT(files, 10);
}

TEST(CalibrationError, ImuSensorYamlStatesTheNominalNoiseAndTruthTheSimulated) {
  ImuSimOptions o;
  EXPECT_EQ(imuSensorYamlString(o.calibration()), imuSensorYamlString(o.trueCalibration()));  // 0: simulated
  o.nominal_noise.acc_noise_density = 4e-3;  // e.g. Kalibr-style inflation of one value
  o.nominal_noise.gyro_random_walk = 1e-4;
  ASSERT_TRUE(validateOptions(o).ok());
  const ImuCalibration nom = o.calibration(), truth = o.trueCalibration();
  EXPECT_EQ(nom.acc_noise_density, 4e-3);
  EXPECT_EQ(nom.gyro_random_walk, 1e-4);
  EXPECT_EQ(nom.gyro_noise_density, o.gyro_noise_density);
  EXPECT_EQ(nom.acc_random_walk, o.acc_random_walk);
  EXPECT_EQ(truth.acc_noise_density, o.acc_noise_density);
  EXPECT_EQ(truth.gyro_random_walk, o.gyro_random_walk);
  o.nominal_noise.acc_random_walk = 5;  // same bounds as the simulated values
  EXPECT_NE(validateOptions(o).message().find("nominal_noise.acc_random_walk"), std::string::npos)
      << validateOptions(o).message();

  // In a dataset: imu0/sensor.yaml states the nominal values, sensor_truth.yaml the simulated ones.
  auto sc = preset();
  ASSERT_TRUE(sc.ok()) << sc.status().message();
  sc->opts.duration_s = 0.1;
  sc->opts.landmarks.enabled = false;
  sc->cameras.clear();
  sc->opts.imu.nominal_noise.acc_noise_density = 4e-3;
  const std::string out = tmpDir("imu_nominal");
  ASSERT_TRUE(writeSimDataset(*sc, out).ok());
  auto stated = readImuSensorYaml((fs::path(out) / "mav0" / "imu0" / "sensor.yaml").string());
  auto simulated = readImuSensorYaml((fs::path(out) / "mav0" / "imu0" / "sensor_truth.yaml").string());
  ASSERT_TRUE(stated.ok() && simulated.ok());
  EXPECT_EQ(stated->acc_noise_density, 4e-3);
  EXPECT_EQ(simulated->acc_noise_density, sc->opts.imu.acc_noise_density);
  EXPECT_EQ(stated->gyro_noise_density, simulated->gyro_noise_density);
}

TEST(RealisticPreset, LoadsWithTheIssueMagnitudes) {
  auto sc = preset();
  ASSERT_TRUE(sc.ok()) << sc.status().message();
  ASSERT_TRUE(validateOptions(sc->opts).ok());
  const ImuSimOptions& imu = sc->opts.imu;
  EXPECT_TRUE(imu.vibration.enabled());
  EXPECT_EQ(imu.initial_acc_bias, Eigen::Vector3d(-0.02, 0.14, 0.09));
  EXPECT_EQ(imu.initial_gyro_bias, Eigen::Vector3d(-0.002, 0.021, 0.078));
  EXPECT_EQ(imu.acc_random_walk, DefaultImuNoise::kAccRandomWalk);  // datasheet
  EXPECT_EQ(imu.gyro_random_walk, DefaultImuNoise::kGyroRandomWalk);
  // 0.3 % scale, ~0.1 deg misalignment.
  EXPECT_NEAR((imu.L_a.diagonal() - Eigen::Vector3d::Ones()).cwiseAbs().maxCoeff(), 0.003, 1e-12);
  EXPECT_NEAR(imu.L_a(1, 0) * 180 / M_PI, 0.1, 1e-3);
  ASSERT_EQ(sc->cameras.size(), 1u);
  EXPECT_EQ(sc->cameras[0].calibration_error.rotation_deg, 0.5);
  EXPECT_EQ(sc->cameras[0].calibration_error.translation_m, 0.01);
}

TEST(RealisticPreset, ImuResidualAgainstTruthHasTheExpectedRms) {
  auto sc = preset();
  ASSERT_TRUE(sc.ok()) << sc.status().message();
  const double dur = 20.0;
  auto traj = buildTrajectory(sc->opts.trajectory, dur);
  ASSERT_TRUE(traj.ok());
  const ImuSimOptions& o = sc->opts.imu;
  const auto s = simulateImu(**traj, o, 0, fromSec(dur), 3);
  ASSERT_EQ(s.size(), 4001u);
  const Eigen::Matrix3d La_inv = o.L_a.inverse(), Lw_inv = o.L_w.inverse();
  Eigen::Vector3d sa = Eigen::Vector3d::Zero(), sg = Eigen::Vector3d::Zero();
  for (const ImuSimSample& x : s) {
    Eigen::Vector3d f, w;
    idealImu(x.truth, o, &f, &w);
    // measurement − ideal − bias = L^-1 v + n: vibration plus datasheet white noise.
    sa += (x.meas.acc - La_inv * f - x.acc_bias).cwiseAbs2();
    sg += (x.meas.gyro - Lw_inv * w - x.gyro_bias).cwiseAbs2();
  }
  sa = (sa / static_cast<double>(s.size())).cwiseSqrt();
  sg = (sg / static_cast<double>(s.size())).cwiseSqrt();
  const double wa = o.acc_noise_density * std::sqrt(o.rate_hz);
  const double wg = o.gyro_noise_density * std::sqrt(o.rate_hz);
  for (int j = 0; j < 3; ++j) {
    const double want_a = std::hypot(o.vibration.acc_rms[j], wa);  // 0.1136 m/s^2
    const double want_g = std::hypot(o.vibration.gyro_rms[j], wg);  // 0.0056 rad/s
    std::printf("axis %d: acc residual %.4f m/s^2 (expected %.4f), gyro %.5f rad/s (expected %.5f)\n", j,
                sa[j], want_a, sg[j], want_g);
    EXPECT_NEAR(sa[j] / want_a, 1.0, 0.04) << j;
    EXPECT_NEAR(sg[j] / want_g, 1.0, 0.04) << j;
  }
}

}  // namespace
}  // namespace msvio::sim
