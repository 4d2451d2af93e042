#include <gtest/gtest.h>

#include "io_test_util.h"
#include "msvio/io/sensor_yaml.h"

namespace msvio {
namespace {

using testing_io::contains;
using testing_io::eurocStatic;
using testing_io::TempDir;
using testing_io::writeFile;

TEST(SensorYaml, ReadsRealEurocCamera) {
  auto c = readCameraSensorYaml(eurocStatic() + "/mav0/cam0/sensor.yaml");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->name, "cam0");
  EXPECT_EQ(c->width, 752);
  EXPECT_EQ(c->height, 480);
  EXPECT_EQ(c->fx, 458.654);
  EXPECT_EQ(c->fy, 457.296);
  EXPECT_EQ(c->cx, 367.215);
  EXPECT_EQ(c->cy, 248.375);
  EXPECT_EQ(c->rate_hz, 20.0);
  EXPECT_EQ(c->distortion, DistortionModel::kRadialTangential);
  ASSERT_EQ(c->distortion_coeffs.size(), 4u);
  EXPECT_EQ(c->distortion_coeffs[0], -0.28340811);
  EXPECT_EQ(c->distortion_coeffs[1], 0.07395907);
  EXPECT_EQ(c->distortion_coeffs[2], 0.00019359);
  EXPECT_EQ(c->distortion_coeffs[3], 1.76187114e-05);
  // Translation is copied exactly; the rotation goes through a quaternion, and the file's
  // rotation block is orthonormal to ~1e-9 only.
  EXPECT_EQ(c->T_bc.p.x(), -0.0216401454975);
  EXPECT_EQ(c->T_bc.p.y(), -0.064676986768);
  EXPECT_EQ(c->T_bc.p.z(), 0.00981073058949);
  Eigen::Matrix3d R;
  R << 0.0148655429818, -0.999880929698, 0.00414029679422, 0.999557249008, 0.0149672133247, 0.025715529948,
      -0.0257744366974, 0.00375618835797, 0.999660727178;
  EXPECT_LT((c->T_bc.R() - R).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_EQ(c->time_offset_ns, 0);
}

TEST(SensorYaml, ReadsRealEurocImu) {
  auto c = readImuSensorYaml(eurocStatic() + "/mav0/imu0/sensor.yaml");
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->name, "imu0");
  EXPECT_EQ(c->gyro_noise_density, 1.6968e-04);
  EXPECT_EQ(c->gyro_random_walk, 1.9393e-05);
  EXPECT_EQ(c->acc_noise_density, 2.0000e-3);
  EXPECT_EQ(c->acc_random_walk, 3.0000e-3);
  EXPECT_EQ(c->rate_hz, 200.0);
  EXPECT_EQ(c->T_bi.matrix(), Eigen::Matrix4d::Identity());
}

TEST(SensorYaml, CameraRoundTripIsExact) {
  TempDir dir;
  CameraCalibration c;
  c.name = "cam3";
  c.width = 640;
  c.height = 400;
  c.fx = 300.123456789012;
  c.fy = 301.0000000001;
  c.cx = 319.5;
  c.cy = 199.25;
  c.distortion = DistortionModel::kEquidistant;
  c.distortion_coeffs = {0.1, -0.01, 1e-3, -1.2345678901234e-5};
  c.T_bc = Pose(Eigen::Quaterniond(0.3, -0.2, 0.9, 0.1).normalized(), Eigen::Vector3d(0.1, -0.02, 0.003));
  c.rate_hz = 30;
  c.time_offset_ns = -1234567;
  const std::string path = dir.str("cam3/sensor.yaml");
  std::filesystem::create_directories(dir.path() / "cam3");
  ASSERT_TRUE(writeCameraSensorYaml(path, c).ok());
  auto r = readCameraSensorYaml(path);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->name, "cam3");
  EXPECT_EQ(r->width, 640);
  EXPECT_EQ(r->height, 400);
  EXPECT_EQ(r->fx, c.fx);
  EXPECT_EQ(r->fy, c.fy);
  EXPECT_EQ(r->cx, c.cx);
  EXPECT_EQ(r->cy, c.cy);
  EXPECT_EQ(r->distortion, c.distortion);
  EXPECT_EQ(r->distortion_coeffs, c.distortion_coeffs);
  EXPECT_EQ(r->rate_hz, 30.0);
  EXPECT_EQ(r->time_offset_ns, -1234567);
  EXPECT_EQ(r->T_bc.p, c.T_bc.p);
  EXPECT_LT((r->T_bc.R() - c.T_bc.R()).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(SensorYaml, ImuRoundTripIsExact) {
  TempDir dir;
  ImuCalibration c;
  c.gyro_noise_density = 1.23456789e-4;
  c.gyro_random_walk = 2e-6;
  c.acc_noise_density = 0.0123;
  c.acc_random_walk = 4.5e-4;
  c.rate_hz = 400;
  c.T_bi = Pose(Eigen::Quaterniond(1, 0.01, 0.02, 0.03).normalized(), Eigen::Vector3d(0.01, 0.02, 0.03));
  const std::string path = dir.str("imu0.yaml");
  ASSERT_TRUE(writeImuSensorYaml(path, c).ok());
  auto r = readImuSensorYaml(path, "imuX");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->name, "imuX");
  EXPECT_EQ(r->gyro_noise_density, c.gyro_noise_density);
  EXPECT_EQ(r->gyro_random_walk, c.gyro_random_walk);
  EXPECT_EQ(r->acc_noise_density, c.acc_noise_density);
  EXPECT_EQ(r->acc_random_walk, c.acc_random_walk);
  EXPECT_EQ(r->rate_hz, 400.0);
  EXPECT_EQ(r->T_bi.p, c.T_bi.p);
  EXPECT_LT((r->T_bi.R() - c.T_bi.R()).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(SensorYaml, WriteToMissingFolderFails) {
  TempDir dir;
  const Status s = writeImuSensorYaml(dir.str("no/such/dir/sensor.yaml"), ImuCalibration{});
  ASSERT_FALSE(s.ok());
  EXPECT_TRUE(contains(s.message(), "no/such/dir/sensor.yaml")) << s.message();
}

TEST(SensorYaml, RadtanAliasAndNone) {
  TempDir dir;
  const std::string base =
      "sensor_type: camera\nT_BS:\n  rows: 4\n  cols: 4\n  data: [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]\n"
      "resolution: [640, 480]\nintrinsics: [500, 500, 320, 240]\n";
  writeFile(dir.path() / "a.yaml",
            base + "distortion_model: radtan\ndistortion_coefficients: [0.1, 0.2, 0.3, 0.4]\n");
  auto a = readCameraSensorYaml(dir.str("a.yaml"));
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_EQ(a->distortion, DistortionModel::kRadialTangential);
  writeFile(dir.path() / "b.yaml", base + "distortion_model: none\ndistortion_coefficients: [0, 0, 0, 0]\n");
  auto b = readCameraSensorYaml(dir.str("b.yaml"));
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_EQ(b->distortion, DistortionModel::kNone);
  EXPECT_TRUE(b->distortion_coeffs.empty());
  writeFile(dir.path() / "c.yaml", base + "timeshift_cam_imu: 0.0025\n");
  auto c = readCameraSensorYaml(dir.str("c.yaml"));
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->time_offset_ns, 2500000);
}

struct BadCase {
  const char* what;
  std::string text;
  const char* expect_key;
  int expect_line;  // 0: no line check
};

TEST(SensorYaml, BadCameraFilesNameFileLineAndKey) {
  TempDir dir;
  const std::string T =
      "T_BS:\n  rows: 4\n  cols: 4\n  data: [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]\n";  // lines 1-4
  const std::vector<BadCase> cases = {
      {"intrinsics not a list", T + "resolution: [640, 480]\nintrinsics: 500\n", "'intrinsics'", 6},
      {"intrinsics wrong count", T + "resolution: [640, 480]\nintrinsics: [1, 2, 3]\n", "'intrinsics'", 6},
      {"non-number element", T + "resolution: [640, 480]\nintrinsics: [500, abc, 320, 240]\n", "'intrinsics'",
       6},
      {"resolution not integer", T + "resolution: [640.5, 480]\nintrinsics: [5, 5, 3, 2]\n", "'resolution'",
       5},
      {"rate wrong type", T + "resolution: [640, 480]\nintrinsics: [5, 5, 3, 2]\nrate_hz: [20]\n",
       "'rate_hz'", 7},
      {"negative rate", T + "resolution: [640, 480]\nintrinsics: [5, 5, 3, 2]\nrate_hz: -1\n", "'rate_hz'",
       7},
      {"missing intrinsics", T + "resolution: [640, 480]\n", "'intrinsics'", 0},
      {"unknown distortion",
       T + "resolution: [640, 480]\nintrinsics: [5, 5, 3, 2]\ndistortion_model: fancy\n",
       "'distortion_model'", 7},
      {"radtan without coefficients",
       T + "resolution: [640, 480]\nintrinsics: [5, 5, 3, 2]\ndistortion_model: radtan\n",
       "'distortion_coefficients'", 0},
      {"T_BS not 4x4", "T_BS:\n  rows: 3\n  cols: 4\n  data: [1,0,0,0, 0,1,0,0, 0,0,1,0]\n", "'T_BS'", 2},
      {"T_BS rows wrong type", "T_BS:\n  rows: four\n  cols: 4\n  data: [1]\n", "'T_BS.rows'", 2},
      {"T_BS not a rotation",
       "T_BS:\n  rows: 4\n  cols: 4\n  data: [2,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]\nresolution: [6, 4]\n"
       "intrinsics: [5, 5, 3, 2]\n",
       "'T_BS'", 2},
      {"wrong sensor type", "sensor_type: imu\n" + T, "'sensor_type'", 1},
      {"camera model", T + "resolution: [640, 480]\nintrinsics: [5, 5, 3, 2]\ncamera_model: omni\n",
       "'camera_model'", 7},
      {"syntax error", T + "resolution: [640, 480\nintrinsics: [5, 5, 3, 2]\n", "YAML syntax error", 0},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    const std::string path = dir.str("bad" + std::to_string(i) + ".yaml");
    writeFile(path, cases[i].text);
    auto r = readCameraSensorYaml(path);
    ASSERT_FALSE(r.ok()) << cases[i].what;
    const std::string m = r.status().message();
    EXPECT_TRUE(contains(m, path)) << cases[i].what << ": " << m;
    EXPECT_TRUE(contains(m, cases[i].expect_key)) << cases[i].what << ": " << m;
    if (cases[i].expect_line > 0) {
      EXPECT_TRUE(contains(m, path + ":" + std::to_string(cases[i].expect_line) + ":"))
          << cases[i].what << ": " << m;
    }
  }
}

TEST(SensorYaml, BadImuFiles) {
  TempDir dir;
  const std::string ok_keys =
      "gyroscope_noise_density: 1e-4\ngyroscope_random_walk: 1e-5\naccelerometer_noise_density: 1e-3\n"
      "rate_hz: 200\n";
  writeFile(dir.path() / "a.yaml", ok_keys);  // accelerometer_random_walk missing
  auto a = readImuSensorYaml(dir.str("a.yaml"));
  ASSERT_FALSE(a.ok());
  EXPECT_TRUE(contains(a.status().message(), "'accelerometer_random_walk' is missing"))
      << a.status().message();
  writeFile(dir.path() / "b.yaml", ok_keys + "accelerometer_random_walk: lots\n");
  auto b = readImuSensorYaml(dir.str("b.yaml"));
  ASSERT_FALSE(b.ok());
  EXPECT_TRUE(contains(b.status().message(), dir.str("b.yaml") + ":5: key 'accelerometer_random_walk'"))
      << b.status().message();
  writeFile(dir.path() / "c.yaml", ok_keys + "accelerometer_random_walk: .nan\n");
  auto c = readImuSensorYaml(dir.str("c.yaml"));
  ASSERT_FALSE(c.ok());
  EXPECT_TRUE(contains(c.status().message(), "not finite")) << c.status().message();
  auto d = readImuSensorYaml(dir.str("missing.yaml"));
  ASSERT_FALSE(d.ok());
  EXPECT_TRUE(contains(d.status().message(), "missing.yaml: cannot open file")) << d.status().message();
  writeFile(dir.path() / "e.yaml", "- 1\n- 2\n");
  auto e = readImuSensorYaml(dir.str("e.yaml"));
  ASSERT_FALSE(e.ok());
  EXPECT_TRUE(contains(e.status().message(), "top level")) << e.status().message();
}

TEST(SensorYaml, DepthAndRangeOptionalKeys) {
  TempDir dir;
  writeFile(dir.path() / "d.yaml",
            "sensor_type: depth\ndepth_scale: 0.0002\nmax_range: 4\ncamera_index: 1\n");
  auto d = readDepthSensorYaml(dir.str("d.yaml"), DepthCalibration{});
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_EQ(d->scale_m, 0.0002);
  EXPECT_EQ(d->max_range_m, 4.0);
  EXPECT_EQ(d->min_range_m, 0.1);
  EXPECT_EQ(d->camera_index, 1);
  writeFile(dir.path() / "e.yaml", "depth_scale: -1\n");
  auto e = readDepthSensorYaml(dir.str("e.yaml"), DepthCalibration{});
  ASSERT_FALSE(e.ok());
  EXPECT_TRUE(contains(e.status().message(), ":1: key 'depth_scale'")) << e.status().message();
  writeFile(dir.path() / "r.yaml",
            "noise_std: 0.05\nT_BS:\n  rows: 4\n  cols: 4\n  data: [1,0,0,0.1, 0,1,0,0, 0,0,1,0, 0,0,0,1]\n");
  auto r = readRangeSensorYaml(dir.str("r.yaml"), RangeCalibration{});
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->noise_std_m, 0.05);
  EXPECT_EQ(r->T_br.p.x(), 0.1);
  EXPECT_EQ(r->max_range_m, 8.0);
}

}  // namespace
}  // namespace msvio
