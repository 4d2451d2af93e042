// EurocWriter: what it writes the EuRoC reader reads back without warnings and exactly
// (stamps, IMU values, calibrations, depth in metres, range, ground truth).
#include <filesystem>

#include <gtest/gtest.h>

#include "msvio/core/so3.h"
#include "msvio/io/euroc_reader.h"
#include "msvio/io/euroc_writer.h"
#include "msvio/io/trajectory_io.h"

namespace msvio {
namespace {
namespace fs = std::filesystem;

TEST(EurocWriter, RoundTripThroughReader) {
  const std::string root = (fs::path(MSVIO_BINARY_DIR) / "euroc_writer_test").string();
  fs::remove_all(root);
  auto w = EurocWriter::create(root);
  ASSERT_TRUE(w.ok()) << w.status().message();
  CameraCalibration cam;
  cam.name = "cam0";
  cam.width = 64;
  cam.height = 48;
  cam.fx = cam.fy = 50.123456789;
  cam.cx = 31.5;
  cam.cy = 23.5;
  cam.distortion = DistortionModel::kRadialTangential;
  cam.distortion_coeffs = {-0.1, 0.01, 1e-4, -2e-4};
  cam.T_bc = Pose(Eigen::Quaterniond(expSO3(Eigen::Vector3d(0.1, -0.2, 0.3))), Eigen::Vector3d(0.01, 0.02, -0.03));
  cam.time_offset_ns = 1234567;
  ASSERT_EQ(*w->addCamera(cam), 0);
  ImuCalibration imu;
  ASSERT_TRUE(w->setImu(imu).ok());
  DepthCalibration dc;
  ASSERT_EQ(*w->addDepth(dc), 0);
  RangeCalibration rc;
  rc.T_br = Pose(Eigen::Quaterniond(expSO3(Eigen::Vector3d(M_PI, 0, 0))), Eigen::Vector3d(0, 0, -0.05));
  ASSERT_TRUE(w->setRange(rc).ok());
  std::vector<ImuSample> samples;
  for (int k = 0; k < 40; ++k) {
    ImuSample s;
    s.t_ns = 1'000'000'000 + k * 5'000'000;
    s.gyro = Eigen::Vector3d(0.1 * k, -1.0 / 3.0, 1e-7 * k);
    s.acc = Eigen::Vector3d(9.81, 0.123456789012345, -k / 7.0);
    samples.push_back(s);
    ASSERT_TRUE(w->writeImu(s).ok());
    GroundTruthState g;
    g.t_ns = s.t_ns;
    g.T_wb = Pose(Eigen::Quaterniond(expSO3(Eigen::Vector3d(0.01 * k, 0.2, -0.1))), Eigen::Vector3d(k, 2, 3));
    g.v_w = Eigen::Vector3d(1, 2, 3) / 7.0;
    ASSERT_TRUE(w->writeGroundTruth(g).ok());
  }
  cv::Mat img(48, 64, CV_8UC1);
  cv::randu(img, 0, 255);
  cv::Mat depth(48, 64, CV_16UC1, cv::Scalar(1500));
  depth.at<uint16_t>(3, 4) = 0;
  for (int f = 0; f < 3; ++f) {
    const Timestamp t = 1'000'000'000 + f * 50'000'000 - cam.time_offset_ns;
    ASSERT_TRUE(w->writeImage(0, t, img).ok());
    ASSERT_TRUE(w->writeDepth(0, t, depth).ok());
    ASSERT_TRUE(w->writeRange({1'000'000'000 + f * 20'000'000, 1.0 + 0.25 * f}).ok());
  }
  EXPECT_FALSE(w->writeImage(3, 0, img).ok());  // no such camera
  ASSERT_TRUE(w->close().ok());

  auto r = openEuroc(root);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->warnings().size(), 0u) << r->warningSummary();
  ASSERT_EQ(r->cameras().size(), 1u);
  const CameraCalibration& c = r->cameras()[0];
  EXPECT_EQ(c.fx, cam.fx);
  EXPECT_EQ(c.distortion_coeffs, cam.distortion_coeffs);
  EXPECT_EQ(c.time_offset_ns, cam.time_offset_ns);
  EXPECT_LT((c.T_bc.matrix() - cam.T_bc.matrix()).norm(), 1e-12);
  ASSERT_EQ(r->imuSamples().size(), samples.size());
  for (size_t k = 0; k < samples.size(); ++k) {
    EXPECT_EQ(r->imuSamples()[k].t_ns, samples[k].t_ns);
    EXPECT_EQ(r->imuSamples()[k].gyro, samples[k].gyro);  // shortest round-trip text: exact
    EXPECT_EQ(r->imuSamples()[k].acc, samples[k].acc);
  }
  ASSERT_EQ(r->imageTimes(0).size(), 3u);
  EXPECT_EQ(r->imageTimes(0)[1], 1'050'000'000 - cam.time_offset_ns);
  ASSERT_EQ(r->depthCameras().size(), 1u);
  auto d = r->loadDepth(DepthFrameRef{r->depthTimes(0)[0], 0, 0});
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_FLOAT_EQ(d->depth.at<float>(0, 0), 1.5f);
  EXPECT_EQ(d->depth.at<float>(3, 4), 0.0f);
  ASSERT_EQ(r->rangeSamples().size(), 3u);
  EXPECT_EQ(r->rangeSamples()[2].range_m, 1.5);
  ASSERT_TRUE(r->rangefinder().has_value());
  EXPECT_LT((r->rangefinder()->T_br.matrix() - rc.T_br.matrix()).norm(), 1e-12);
  auto gt = io::readGroundTruth(root);
  ASSERT_TRUE(gt.ok()) << gt.status().message();
  ASSERT_EQ(gt->poses.size(), 40u);
  EXPECT_EQ(gt->poses[7].pose.p, Eigen::Vector3d(7, 2, 3));
  ASSERT_EQ(gt->velocity.size(), 40u);
  EXPECT_EQ(gt->velocity[3], Eigen::Vector3d(1, 2, 3) / 7.0);
}

}  // namespace
}  // namespace msvio
