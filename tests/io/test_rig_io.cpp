// Loading the sensor rig: from a dataset's sensor.yaml files and from Kalibr's YAML.
#include <gtest/gtest.h>

#include "io_test_util.h"
#include "msvio/io/euroc_reader.h"
#include "msvio/io/rig_io.h"
#include "msvio/io/sensor_yaml.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace msvio {
namespace {

using testing_io::contains;
using testing_io::eurocStatic;
using testing_io::TempDir;
using testing_io::writeFile;

std::string kalibrData(const std::string& name) { return std::string(MSVIO_SOURCE_DIR) + "/tests/io/data/" + name; }

TEST(RigIo, FromTheRealEurocFolder) {
  auto reader = openEuroc(eurocStatic());
  ASSERT_TRUE(reader.ok()) << reader.status().message();
  const Rig rig = rigFromDataset(*reader);
  ASSERT_EQ(rig.cameras.size(), 2u);
  EXPECT_EQ(rig.cameras[1].name, "cam1");
  EXPECT_EQ(rig.cameras[0].fx, 458.654);
  EXPECT_EQ(rig.imu.gyro_noise_density, 1.6968e-04);
  EXPECT_EQ(rig.imu.acc_random_walk, 3.0e-3);
  EXPECT_TRUE(rig.imuIsBody());  // EuRoC's imu0 T_BS is the identity
  EXPECT_TRUE(contains(rig.imu_source, "imu0/sensor.yaml")) << rig.imu_source;
  EXPECT_TRUE(rig.depth.empty());
  EXPECT_FALSE(rig.rangefinder);
  EXPECT_TRUE(rig.validate().ok());
  // The camera extrinsics in the IMU frame are the body-frame ones when IMU = body.
  EXPECT_LT((rig.T_ic(0).matrix() - rig.cameras[0].T_bc.matrix()).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(RigIo, DatasetWithoutImuCalibrationHasTheDefaults) {
  auto reader = openEuroc(eurocStatic(), [] {
    DatasetOptions o;
    o.use_imu = false;
    return o;
  }());
  ASSERT_TRUE(reader.ok()) << reader.status().message();
  const Rig rig = rigFromDataset(*reader);
  EXPECT_TRUE(rig.imu_source.empty());
  EXPECT_EQ(rig.imu.acc_noise_density, DefaultImuNoise::kAccNoiseDensity);
}

TEST(RigIo, KalibrCamchainAndImu) {
  auto rig = readKalibrRig(kalibrData("kalibr_camchain.yaml"), kalibrData("kalibr_imu.yaml"));
  ASSERT_TRUE(rig.ok()) << rig.status().message();
  ASSERT_EQ(rig->cameras.size(), 2u);
  const CameraCalibration& c0 = rig->cameras[0];
  const CameraCalibration& c1 = rig->cameras[1];
  EXPECT_EQ(c0.name, "cam0");
  EXPECT_EQ(c0.width, 752);
  EXPECT_EQ(c0.height, 480);
  EXPECT_EQ(c0.fx, 458.654);
  EXPECT_EQ(c0.cy, 248.375);
  EXPECT_EQ(c0.distortion, DistortionModel::kRadialTangential);
  ASSERT_EQ(c0.distortion_coeffs.size(), 4u);
  EXPECT_EQ(c0.distortion_coeffs[3], 1.76187114e-05);
  EXPECT_EQ(c1.distortion, DistortionModel::kEquidistant);
  // timeshift_cam_imu [s] → time_offset_ns, same sign (t_imu = t_cam + shift).
  EXPECT_EQ(c0.time_offset_ns, 1'500'000);
  EXPECT_EQ(c1.time_offset_ns, -700'000);
  EXPECT_EQ(rig->imuTime(0, 1'000'000'000), 1'001'500'000);
  // T_cam_imu is the inverse of the camera pose in the IMU (= body) frame: the example was
  // made by inverting EuRoC's T_BS, so the EuRoC sensor.yaml poses come back.
  for (int k = 0; k < 2; ++k) {
    auto euroc = readCameraSensorYaml(eurocStatic() + "/mav0/cam" + std::to_string(k) + "/sensor.yaml");
    ASSERT_TRUE(euroc.ok()) << euroc.status().message();
    EXPECT_LT((rig->cameras[k].T_bc.matrix() - euroc->T_bc.matrix()).cwiseAbs().maxCoeff(), 1e-9) << k;
  }
  EXPECT_TRUE(rig->imuIsBody());
  EXPECT_EQ(rig->imu.acc_noise_density, 1.86e-03);
  EXPECT_EQ(rig->imu.acc_random_walk, 4.33e-04);
  EXPECT_EQ(rig->imu.gyro_noise_density, 1.87e-04);
  EXPECT_EQ(rig->imu.gyro_random_walk, 2.66e-05);
  EXPECT_EQ(rig->imu.rate_hz, 400.0);
  EXPECT_EQ(rig->imu_source, kalibrData("kalibr_imu.yaml"));
}

TEST(RigIo, KalibrMultiImuLayoutWithBodyTransform) {
  TempDir dir;
  // Kalibr's multi-IMU layout: the IMU inside imu0, with T_i_b (x_i = T_i_b x_b). A camera at
  // the IMU origin: its body pose is then the IMU's, T_bi = T_i_b⁻¹.
  writeFile(dir.path() / "imu.yaml",
            "imu0:\n  T_i_b:\n  - [0.0, 1.0, 0.0, 0.05]\n  - [-1.0, 0.0, 0.0, 0.0]\n  - [0.0, 0.0, 1.0, 0.0]\n"
            "  - [0.0, 0.0, 0.0, 1.0]\n  accelerometer_noise_density: 0.01\n  accelerometer_random_walk: 0.0002\n"
            "  gyroscope_noise_density: 0.0005\n  gyroscope_random_walk: 4.0e-06\n  update_rate: 200.0\n");
  writeFile(dir.path() / "camchain.yaml",
            "cam0:\n  T_cam_imu: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n  camera_model: pinhole\n"
            "  distortion_model: none\n  intrinsics: [400, 400, 320, 240]\n  resolution: [640, 480]\n");
  auto rig = readKalibrRig(dir.str("camchain.yaml"), dir.str("imu.yaml"));
  ASSERT_TRUE(rig.ok()) << rig.status().message();
  EXPECT_FALSE(rig->imuIsBody());
  EXPECT_EQ(rig->imu.acc_noise_density, 0.01);
  EXPECT_LT((rig->cameras[0].T_bc.matrix() - rig->imu.T_bi.matrix()).cwiseAbs().maxCoeff(), 1e-15);
  // T_i_b maps body to IMU: the body origin sits at (0.05, 0, 0) in the IMU frame.
  EXPECT_LT((rig->imu.T_bi.inverse().p - Eigen::Vector3d(0.05, 0, 0)).norm(), 1e-15);
  EXPECT_LT((rig->T_ic(0).matrix() - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(rig->cameras[0].time_offset_ns, 0);
}

TEST(RigIo, KalibrErrorsNameFileLineAndKey) {
  TempDir dir;
  const std::string good_cam =
      "  camera_model: pinhole\n  distortion_model: radtan\n  distortion_coeffs: [0, 0, 0, 0]\n"
      "  intrinsics: [400, 400, 320, 240]\n  resolution: [640, 480]\n";
  const std::string identity = "  T_cam_imu: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n";
  struct Case {
    std::string text, expect;
  };
  const Case cases[] = {
      {"cam0:\n" + good_cam, "required key 'T_cam_imu' is missing"},
      {"cam0:\n  camera_model: omni\n" + identity, "cam0.camera_model': unsupported model 'omni'"},
      {"cam0:\n" + good_cam + "  T_cam_imu: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0]]\n", "expected 4 rows"},
      {"cam0:\n" + good_cam + "  T_cam_imu: [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]\n",
       "not a rotation"},
      {"cam0:\n" + good_cam + identity + "  timeshift_cam_imu: 5.0\n", "timeshift_cam_imu': 5 s is not a plausible"},
      {"cam0:\n  camera_model: pinhole\n  distortion_model: fov\n  intrinsics: [1, 1, 1, 1]\n"
       "  resolution: [640, 480]\n" + identity,
       "unsupported model 'fov'"},
      {"cam1:\n" + good_cam + identity, "no camera (expected keys cam0"},
  };
  for (const Case& c : cases) {
    writeFile(dir.path() / "camchain.yaml", c.text);
    auto rig = readKalibrRig(dir.str("camchain.yaml"));
    ASSERT_FALSE(rig.ok()) << c.text;
    EXPECT_TRUE(contains(rig.status().message(), c.expect)) << rig.status().message();
    EXPECT_TRUE(contains(rig.status().message(), dir.str("camchain.yaml"))) << rig.status().message();
  }
  // A line number where the problem has one.
  writeFile(dir.path() / "camchain.yaml", "cam0:\n  camera_model: omni\n" + identity);
  EXPECT_TRUE(contains(readKalibrRig(dir.str("camchain.yaml")).status().message(), "camchain.yaml:2"));
  // The IMU file: a missing noise key.
  writeFile(dir.path() / "camchain.yaml", "cam0:\n" + good_cam + identity);
  writeFile(dir.path() / "imu.yaml", "accelerometer_noise_density: 0.01\nupdate_rate: 200\n");
  auto rig = readKalibrRig(dir.str("camchain.yaml"), dir.str("imu.yaml"));
  ASSERT_FALSE(rig.ok());
  EXPECT_TRUE(contains(rig.status().message(), "accelerometer_random_walk")) << rig.status().message();
}

TEST(RigIo, ValidateNamesTheSensor) {
  Rig rig = Rig::fromCameras({CameraCalibration()});
  EXPECT_TRUE(rig.validate().ok());
  rig.cameras[0].time_offset_ns = 2'000'000'000;
  EXPECT_TRUE(contains(rig.validate().message(), "camera 0 'cam0': time offset")) << rig.validate().message();
  rig.cameras[0].time_offset_ns = 0;
  rig.imu.gyro_random_walk = 0.0;
  EXPECT_TRUE(contains(rig.validate().message(), "IMU 'imu0'")) << rig.validate().message();
  rig.imu.gyro_random_walk = 1e-5;
  DepthCalibration d;
  d.camera_index = 3;
  rig.depth.push_back(d);
  EXPECT_TRUE(contains(rig.validate().message(), "registered to camera 3")) << rig.validate().message();
  EXPECT_FALSE(Rig().validate().ok());
}

TEST(RigIo, CameraMasksPerCamera) {
  // dataset.masks: camera k's mask from a grey PNG of its size, binarized; "" leaves a camera
  // without one; every bad input is refused naming the file.
  TempDir dir;
  Rig rig = Rig::fromCameras({CameraCalibration{}, CameraCalibration{}});  // 752 x 480
  cv::Mat m(480, 752, CV_8UC1, cv::Scalar(0));
  m(cv::Rect(0, 0, 376, 480)).setTo(7);  // left half allowed (any non-zero value)
  const std::string good = dir.str("mask.png");
  ASSERT_TRUE(cv::imwrite(good, m));
  ASSERT_TRUE(attachCameraMasks(rig, {"", good}).ok());
  ASSERT_EQ(rig.masks.size(), 2u);
  EXPECT_TRUE(rig.masks[0].empty());
  ASSERT_EQ(rig.masks[1].type(), CV_8UC1);
  EXPECT_EQ(rig.masks[1].at<uint8_t>(10, 10), 255);
  EXPECT_EQ(rig.masks[1].at<uint8_t>(10, 700), 0);
  EXPECT_EQ(cv::countNonZero(rig.masks[1]), 376 * 480);

  auto refused = [&](const std::vector<std::string>& files, const std::string& what) {
    Rig r = rig;
    const Status s = attachCameraMasks(r, files);
    EXPECT_FALSE(s.ok()) << what;
    EXPECT_TRUE(contains(s.message(), what)) << s.message();
  };
  refused({dir.str("none.png")}, "none.png");
  refused({good, good, good}, "3 masks for 2 camera(s)");
  const std::string small = dir.str("small.png");
  ASSERT_TRUE(cv::imwrite(small, cv::Mat(100, 100, CV_8UC1, cv::Scalar(255))));
  refused({small}, "small.png");
  const std::string black = dir.str("black.png");
  ASSERT_TRUE(cv::imwrite(black, cv::Mat(480, 752, CV_8UC1, cv::Scalar(0))));
  refused({black}, "allows no pixel");
  writeFile(dir.str("junk.png"), "not a png");
  refused({dir.str("junk.png")}, "junk.png");
}

}  // namespace
}  // namespace msvio
