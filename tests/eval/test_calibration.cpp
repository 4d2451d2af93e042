// compareCameraCalibration / compareCalibrationFiles: calibration.csv (msvio run's online
// calibration) against a true calibration, and its table, JSON and HTML sections.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "msvio/core/so3.h"
#include "msvio/eval/calibration.h"
#include "msvio/eval/eval_files.h"
#include "msvio/io/sensor_yaml.h"
#include "msvio/io/trajectory_io.h"

namespace msvio::eval {
namespace {

namespace fs = std::filesystem;

constexpr double kRadToDeg = 180.0 / M_PI;
const Timestamp kT0 = 1'000'000'000'000LL;

CalibrationTruth truth() {
  CalibrationTruth t;
  t.camera = "cam0";
  t.T_bc = Pose(Eigen::Quaterniond(Eigen::AngleAxisd(1.2, Eigen::Vector3d(1, -2, 0.5).normalized())),
                Eigen::Vector3d(0.05, -0.02, 0.01));
  t.time_offset_s = -0.003;
  return t;
}

/// A row of `camera` at keyframe k: the truth with a 0.01 rad error about the camera's z axis
/// (q_true ⊗ Exp), p off by (2, 0, −1) mm, d off by 1.5 ms; σ = 0 (not estimated) at k = 0.
io::StampedCalibration row(int k, const std::string& camera = "cam0") {
  const CalibrationTruth t = truth();
  io::StampedCalibration r;
  r.t_ns = kT0 + k * 100'000'000LL;
  r.camera = camera;
  r.estimate.T_ic = Pose(t.T_bc.q * expQuat(Eigen::Vector3d(0, 0, 0.01)), t.T_bc.p + Eigen::Vector3d(0.002, 0, -0.001));
  r.estimate.time_offset_s = t.time_offset_s + 0.0015;
  if (k > 0) r.estimate.sigma << 0.001, 0.001, 0.001, 0.005, 0.005, 0.02, 0.0005;
  return r;
}

// Hand-computed: e_θ = (0, 0, 0.01) about the camera axes (not R_trueᵀ of it), e/σ and the NEES
// of each block, σ = 0 rows left out of the NEES, and e_p turned into the IMU frame by R_biᵀ.
TEST(Calibration, KnownRotationTranslationAndTimeOffsetErrors) {
  std::vector<io::StampedCalibration> rows;
  for (int k = 0; k < 4; ++k) rows.push_back(row(k));
  rows.push_back(row(1, "cam1"));  // another camera's row: not cam0's
  auto c = compareCameraCalibration(rows, truth(), Eigen::Matrix3d::Identity(), 0.95);
  ASSERT_TRUE(c.ok()) << c.status().message();
  ASSERT_EQ(c->t.size(), 4u);
  EXPECT_DOUBLE_EQ(c->t.back(), 0.3);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_LT((c->rotation.error[i] - Eigen::Vector3d(0, 0, 0.01)).norm(), 1e-12);
    EXPECT_LT((c->translation.error[i] - Eigen::Vector3d(0.002, 0, -0.001)).norm(), 1e-15);
    EXPECT_NEAR(c->time_offset.error[i].x(), 0.0015, 1e-15);
  }
  EXPECT_LT((c->translation.rmse - Eigen::Vector3d(0.002, 0, 0.001)).norm(), 1e-15);
  EXPECT_NEAR(c->rotation.rmse.z(), 0.01, 1e-12);
  // NEES: p (2² + 0 + 1²) = 5, θ (0.01 / 0.02)² = 0.25, d (1.5 / 0.5)² = 9; keyframes 1..3 only.
  EXPECT_EQ(c->translation.nees.count, 3u);
  EXPECT_NEAR(c->translation.nees.mean, 5.0, 1e-9);
  EXPECT_NEAR(c->rotation.nees.mean, 0.25, 1e-9);
  EXPECT_NEAR(c->time_offset.nees.mean, 9.0, 1e-9);
  EXPECT_EQ(c->time_offset.nees.dof, 1);
  EXPECT_NEAR(c->time_offset.nees.bound, 3.841, 1e-3);
  EXPECT_EQ(c->time_offset.nees.fraction_inside, 0.0);
  EXPECT_TRUE(std::isnan(c->translation.nees.values[0]));  // keyframe 0: σ = 0, no NEES
  EXPECT_LT((c->translation.final_normalized - Eigen::Vector3d(2, 0, -1)).norm(), 1e-12);
  EXPECT_NEAR(c->rotation.final_normalized.z(), 0.5, 1e-9);
  EXPECT_NEAR(c->time_offset.final_normalized.x(), 3.0, 1e-9);
  EXPECT_NEAR(c->time_offset.final_sigma.x(), 0.0005, 1e-15);

  // The IMU turned 90° about z in the body frame: δp is the IMU frame's, R_biᵀ (p_est − p_true).
  const Eigen::Matrix3d R_bi = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  auto turned = compareCameraCalibration(rows, truth(), R_bi, 0.95);
  ASSERT_TRUE(turned.ok());
  EXPECT_LT((turned->translation.final_error - Eigen::Vector3d(0, -0.002, -0.001)).norm(), 1e-15);
  EXPECT_LT((turned->rotation.final_error - Eigen::Vector3d(0, 0, 0.01)).norm(), 1e-12);  // frame-free

  CalibrationTruth other = truth();
  other.camera = "cam9";
  EXPECT_FALSE(compareCameraCalibration(rows, other, Eigen::Matrix3d::Identity(), 0.95).ok());
}

// A block that is never estimated (σ = 0) has no NEES and no error/σ, but its error is reported.
TEST(Calibration, BlockWithZeroSigmaIsNotEstimatedButKeepsItsError) {
  std::vector<io::StampedCalibration> rows;
  for (int k = 1; k < 4; ++k) {
    rows.push_back(row(k));
    rows.back().estimate.sigma(6) = 0.0;
  }
  auto c = compareCameraCalibration(rows, truth(), Eigen::Matrix3d::Identity(), 0.95);
  ASSERT_TRUE(c.ok());
  EXPECT_FALSE(c->time_offset.estimated());
  EXPECT_EQ(c->time_offset.nees.count, 0u);
  EXPECT_TRUE(std::isnan(c->time_offset.final_normalized.x()));
  EXPECT_NEAR(c->time_offset.rmse.x(), 0.0015, 1e-15);
  EXPECT_TRUE(c->rotation.estimated());
}

class CalibrationFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(MSVIO_BINARY_DIR) / "test_tmp" /
           (std::string("eval_calibration_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "ds" / "mav0" / "cam0");
    fs::create_directories(dir_ / "ds" / "mav0" / "cam1");
    csv_ = (dir_ / "calibration.csv").string();
    auto w = io::CalibrationWriter::open(csv_);
    ASSERT_TRUE(w.ok());
    for (int k = 0; k < 5; ++k) {
      for (const char* cam : {"cam0", "cam1"}) {
        const io::StampedCalibration r = row(k, cam);
        w->write(r.t_ns, r.camera, r.estimate, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), {});
      }
    }
    ASSERT_TRUE(w->close().ok());
    // cam0: a truth and a (different) nominal file; cam1: only the nominal sensor.yaml.
    CameraCalibration cam;
    cam.T_bc = truth().T_bc;
    cam.time_offset_ns = fromSec(truth().time_offset_s);
    ASSERT_TRUE(writeCameraSensorYaml(truth0(), cam).ok());
    CameraCalibration nominal = cam;
    nominal.time_offset_ns = 0;
    ASSERT_TRUE(writeCameraSensorYaml((dir_ / "ds/mav0/cam0/sensor.yaml").string(), nominal).ok());
    ASSERT_TRUE(writeCameraSensorYaml((dir_ / "ds/mav0/cam1/sensor.yaml").string(), nominal).ok());
  }
  std::string truth0() const { return (dir_ / "ds/mav0/cam0/sensor_truth.yaml").string(); }
  CalibrationInputs inputs(std::vector<std::string> truths, std::string dataset = "") const {
    CalibrationInputs in;
    in.csv_path = csv_;
    in.truth_files = std::move(truths);
    in.dataset_path = std::move(dataset);
    return in;
  }
  std::string write(const std::string& name, const std::string& text) const {
    const std::string p = (dir_ / name).string();
    std::ofstream(p) << text;
    return p;
  }
  fs::path dir_;
  std::string csv_;
};

// A truth file is matched to its camera by its folder; a dataset supplies the rest (the nominal
// sensor.yaml where there is no sensor_truth.yaml, with a note).
TEST_F(CalibrationFiles, TruthFilesAndDatasetPerCamera) {
  auto only0 = compareCalibrationFiles(inputs({truth0()}), 0.95);
  ASSERT_TRUE(only0.ok()) << only0.status().message();
  ASSERT_EQ(only0->cameras.size(), 1u);
  EXPECT_EQ(only0->cameras[0].truth.camera, "cam0");
  EXPECT_EQ(only0->cameras[0].truth.source, truth0());
  EXPECT_NEAR(only0->cameras[0].time_offset.final_error.x(), 0.0015, 1e-12);
  ASSERT_EQ(only0->notes.size(), 1u);
  EXPECT_NE(only0->notes[0].find("camera 'cam1' has no truth"), std::string::npos) << only0->notes[0];

  auto both = compareCalibrationFiles(inputs({}, (dir_ / "ds").string()), 0.95);
  ASSERT_TRUE(both.ok()) << both.status().message();
  ASSERT_EQ(both->cameras.size(), 2u);
  EXPECT_FALSE(both->cameras[0].truth.nominal);
  EXPECT_TRUE(both->cameras[1].truth.nominal);
  EXPECT_NEAR(both->cameras[1].time_offset.final_error.x(), -0.0015, 1e-12);  // against the nominal 0
  ASSERT_EQ(both->notes.size(), 1u);
  EXPECT_NE(both->notes[0].find("nominal"), std::string::npos) << both->notes[0];

  // CAMERA=PATH names the camera whatever the folder: cam1 against cam0's truth file.
  auto named = compareCalibrationFiles(inputs({"cam1=" + truth0()}, (dir_ / "ds/mav0").string()), 0.95);
  ASSERT_TRUE(named.ok()) << named.status().message();
  ASSERT_EQ(named->cameras.size(), 2u);
  EXPECT_EQ(named->cameras[1].truth.source, truth0());
  EXPECT_EQ(named->cameras[0].truth.source, truth0());  // cam0 from the dataset (given as its mav0/)
  EXPECT_TRUE(named->notes.empty());
}

TEST_F(CalibrationFiles, BadInputsNameTheFile) {
  auto no_truth = compareCalibrationFiles(inputs({}), 0.95);
  ASSERT_FALSE(no_truth.ok());
  EXPECT_NE(no_truth.status().message().find("no calibration truth"), std::string::npos);

  auto missing = compareCalibrationFiles(inputs({(dir_ / "ds/mav0/cam0/nope.yaml").string()}), 0.95);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("nope.yaml"), std::string::npos) << missing.status().message();

  const std::string broken = write("ds/mav0/cam0/broken.yaml", "sensor_type: camera\nrate_hz: [20,\n");
  auto malformed = compareCalibrationFiles(inputs({broken}), 0.95);
  ASSERT_FALSE(malformed.ok());
  EXPECT_NE(malformed.status().message().find(broken + ":"), std::string::npos) << malformed.status().message();

  auto unknown_camera = compareCalibrationFiles(inputs({"cam7=" + truth0()}), 0.95);
  ASSERT_FALSE(unknown_camera.ok());
  EXPECT_NE(unknown_camera.status().message().find("camera 'cam7' is not in calibration.csv (cameras: cam0, cam1)"),
            std::string::npos)
      << unknown_camera.status().message();

  CalibrationInputs bad_csv = inputs({truth0()});
  bad_csv.csv_path = write("garbage.csv", "not,a,calibration\n");
  auto garbage = compareCalibrationFiles(bad_csv, 0.95);
  ASSERT_FALSE(garbage.ok());
  EXPECT_NE(garbage.status().message().find("garbage.csv: no valid calibration.csv row"), std::string::npos)
      << garbage.status().message();

  auto no_dataset = compareCalibrationFiles(inputs({}, (dir_ / "nowhere").string()), 0.95);
  ASSERT_FALSE(no_dataset.ok());
  EXPECT_NE(no_dataset.status().message().find("nowhere: no such dataset folder"), std::string::npos);
}

// Through evaluateFiles as `msvio eval --calibration` does: table, JSON block, HTML section.
TEST_F(CalibrationFiles, ReportHasTheSectionOnlyWhenGiven) {
  Trajectory traj;
  for (int k = 0; k < 50; ++k) {
    traj.push_back({kT0 + k * 100'000'000LL, Pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.1 * k, 0, 0))});
  }
  ASSERT_TRUE(io::writeTumTrajectory((dir_ / "est.tum").string(), traj).ok());
  ASSERT_TRUE(io::writeTumTrajectory((dir_ / "gt.tum").string(), traj).ok());
  ReportInputs in;
  in.est_path = (dir_ / "est.tum").string();
  in.gt_path = (dir_ / "gt.tum").string();
  auto plain = evaluateFiles(in, EvalOptions{});
  ASSERT_TRUE(plain.ok()) << plain.status().message();
  EXPECT_FALSE(plain->result.calibration.has_value());
  EXPECT_EQ(toHtml(plain->result, in).find("Online calibration"), std::string::npos);
  EXPECT_EQ(formatTable(plain->result).find("Online calibration"), std::string::npos);
  EXPECT_FALSE(nlohmann::json::parse(toJson(plain->result, in)).contains("calibration"));

  in.calibration = inputs({truth0()});
  auto fe = evaluateFiles(in, EvalOptions{});
  ASSERT_TRUE(fe.ok()) << fe.status().message();
  ASSERT_TRUE(fe->result.calibration.has_value());
  const std::string table = formatTable(fe->result);
  EXPECT_NE(table.find("Online calibration vs truth"), std::string::npos) << table;
  EXPECT_NE(table.find("camera 'cam1' has no truth"), std::string::npos) << table;  // the note
  const std::string html = toHtml(fe->result, in);
  EXPECT_NE(html.find("<h2>Online calibration: estimate (±3&#963;) vs truth</h2>"), std::string::npos);
  for (const char* id : {"calib0-p0", "calib0-p2", "calib0-r2", "calib0-d0"}) {
    EXPECT_NE(html.find(id), std::string::npos) << id;
  }
  EXPECT_EQ(html.find("calib0-d1"), std::string::npos);  // the time offset has one axis
  const nlohmann::json j = nlohmann::json::parse(toJson(fe->result, in));
  ASSERT_TRUE(j.contains("calibration"));
  ASSERT_EQ(j["calibration"].size(), 1u);
  const nlohmann::json& c = j["calibration"][0];
  EXPECT_EQ(c["camera"], "cam0");
  EXPECT_EQ(c["keyframes"], 5);
  EXPECT_NEAR(c["rotation_deg"]["final_error"][2].get<double>(), 0.01 * kRadToDeg, 1e-9);
  EXPECT_NEAR(c["translation_m"]["final_error_over_sigma"][0].get<double>(), 2.0, 1e-9);
  EXPECT_NEAR(c["time_offset_ms"]["final_error"].get<double>(), 1.5, 1e-9);
  EXPECT_NEAR(c["time_offset_ms"]["nees"]["mean"].get<double>(), 9.0, 1e-6);
  EXPECT_EQ(c["time_offset_ms"]["nees"]["count"], 4);
  EXPECT_TRUE(c["translation_m"]["series"]["sigma"][0][0].get<double>() == 0.0);  // keyframe 0: not estimated
  EXPECT_EQ(j["inputs"]["calibration"], csv_);
}

}  // namespace
}  // namespace msvio::eval
