#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include "msvio/io/trajectory_io.h"

namespace msvio::io {
namespace {

namespace fs = std::filesystem;

const std::string kEurocGt = "../shared/data/euroc_v101_static/mav0/state_groundtruth_estimate0/data.csv";

class TrajectoryIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(MSVIO_BINARY_DIR) / "test_tmp" /
           (std::string("trajectory_io_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  std::string write(const std::string& name, const std::string& text) {
    const std::string p = (dir_ / name).string();
    std::ofstream(p) << text;
    return p;
  }
  fs::path dir_;
};

TEST(ParseSeconds, ExactNanoseconds) {
  Timestamp t = 0;
  ASSERT_TRUE(parseSecondsToNs("1403715273.262142976", &t));
  EXPECT_EQ(t, 1403715273262142976LL);
  ASSERT_TRUE(parseSecondsToNs("12.5", &t));
  EXPECT_EQ(t, 12'500'000'000LL);
  ASSERT_TRUE(parseSecondsToNs("7", &t));
  EXPECT_EQ(t, 7'000'000'000LL);
  ASSERT_TRUE(parseSecondsToNs("0.0000000016", &t));  // rounds to 2 ns
  EXPECT_EQ(t, 2);
  ASSERT_TRUE(parseSecondsToNs("-1.5", &t));
  EXPECT_EQ(t, -1'500'000'000LL);
  ASSERT_TRUE(parseSecondsToNs("1.5e3", &t));
  EXPECT_EQ(t, 1'500'000'000'000LL);
  EXPECT_FALSE(parseSecondsToNs("1.2.3", &t));
  EXPECT_FALSE(parseSecondsToNs("abc", &t));
  EXPECT_FALSE(parseSecondsToNs("nan", &t));
  EXPECT_FALSE(parseSecondsToNs("", &t));
  EXPECT_EQ(formatNsAsSeconds(1403715273262142976LL), "1403715273.262142976");
  EXPECT_EQ(formatNsAsSeconds(-1'500'000'000LL), "-1.500000000");
  EXPECT_EQ(formatNsAsSeconds(5), "0.000000005");
}

TEST(ParseSeconds, BeyondInt64NanosecondsIsRejectedNotWrapped) {
  Timestamp t = 0;
  // 9300000000 s passed the old guard (applied before the last digit) and wrapped negative.
  EXPECT_FALSE(parseSecondsToNs("9300000000.0", &t));
  bool out_of_range = false;
  EXPECT_FALSE(parseSecondsToNs("9300000000.0", &t, &out_of_range));
  EXPECT_TRUE(out_of_range);
  EXPECT_FALSE(parseSecondsToNs("-9300000000", &t, &out_of_range));
  EXPECT_TRUE(out_of_range);
  EXPECT_FALSE(parseSecondsToNs("123456789012345678901234567890.5", &t, &out_of_range));
  EXPECT_TRUE(out_of_range);
  EXPECT_FALSE(parseSecondsToNs("1403715273262142976", &t, &out_of_range));  // nanoseconds as seconds
  EXPECT_TRUE(out_of_range);
  EXPECT_FALSE(parseSecondsToNs("9.3e9", &t, &out_of_range));
  EXPECT_TRUE(out_of_range);
  // The limit itself, to the nanosecond: 2^63 - 1 ns parses, one more does not.
  ASSERT_TRUE(parseSecondsToNs("9223372036.854775807", &t, &out_of_range));
  EXPECT_FALSE(out_of_range);
  EXPECT_EQ(t, std::numeric_limits<int64_t>::max());
  EXPECT_FALSE(parseSecondsToNs("9223372036.854775808", &t, &out_of_range));
  EXPECT_TRUE(out_of_range);
  EXPECT_FALSE(parseSecondsToNs("9223372036.8547758075", &t, &out_of_range));  // rounds past it
  EXPECT_TRUE(out_of_range);
  ASSERT_TRUE(parseSecondsToNs("-9223372036.854775807", &t));
  EXPECT_EQ(t, -std::numeric_limits<int64_t>::max());
  // Long digit strings that are in range (leading zeros, many decimals) still parse.
  ASSERT_TRUE(parseSecondsToNs("000000000000000000000012.50000000000000000000", &t));
  EXPECT_EQ(t, 12'500'000'000LL);
  // Garbage after too many digits is malformed, not out of range.
  EXPECT_FALSE(parseSecondsToNs("99999999999999999999x", &t, &out_of_range));
  EXPECT_FALSE(out_of_range);
}

TEST_F(TrajectoryIoTest, OutOfRangeStampIsAnErrorNamingFileAndLine) {
  const std::string p = write("far.tum",
                              "# t x y z qx qy qz qw\n"
                              "1.0 0 0 0 0 0 0 1\n"
                              "9300000000.0 0 0 0 0 0 0 1\n");
  auto traj = readTumTrajectory(p);
  ASSERT_FALSE(traj.ok());
  EXPECT_NE(traj.status().message().find(p + ":3: time stamp '9300000000.0' is out of range"),
            std::string::npos)
      << traj.status().message();
  std::string cov_row = "9300000000.0";
  for (int k = 0; k < 21; ++k) cov_row += " 0";
  auto cov = readCovariance(write("far_cov.txt", cov_row + "\n"));
  ASSERT_FALSE(cov.ok());
  EXPECT_NE(cov.status().message().find(":1: time stamp '9300000000.0' is out of range"), std::string::npos)
      << cov.status().message();
}

TEST_F(TrajectoryIoTest, TumRoundTripIsExact) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-100.0, 100.0);
  Trajectory traj;
  Timestamp t = 1403715273262142976LL;
  for (int i = 0; i < 200; ++i) {
    t += 1 + static_cast<Timestamp>(std::abs(u(rng)) * 1e6);
    Eigen::Quaterniond q(Eigen::Vector4d(u(rng), u(rng), u(rng), u(rng)).normalized());
    traj.push_back({t, Pose(q, Eigen::Vector3d(u(rng), u(rng), u(rng)) * 1e-3)});
  }
  const std::string p = (dir_ / "traj.tum").string();
  ASSERT_TRUE(writeTumTrajectory(p, traj, "test").ok());
  ReadReport report;
  Result<Trajectory> back = readTumTrajectory(p, &report);
  ASSERT_TRUE(back.ok()) << back.status().message();
  ASSERT_EQ(back->size(), traj.size());
  EXPECT_EQ(report.rows_accepted, traj.size());
  EXPECT_TRUE(report.warnings.empty());
  for (std::size_t i = 0; i < traj.size(); ++i) {
    EXPECT_EQ((*back)[i].t_ns, traj[i].t_ns);
    EXPECT_EQ((*back)[i].pose.p, traj[i].pose.p);  // bit-exact positions
    // The reader renormalizes, which may change the last bit of an already unit quaternion.
    EXPECT_LT(((*back)[i].pose.q.coeffs() - traj[i].pose.q.coeffs()).norm(), 1e-15);
  }
}

TEST_F(TrajectoryIoTest, TumBadRowsAreSkippedWithFileAndLine) {
  const std::string p = write("bad.tum",
                              "# comment\n"
                              "1.0 0 0 0 0 0 0 1\n"
                              "2.0 0 0 0 0 0 1\n"          // line 3: 7 columns
                              "3.0 0 nan 0 0 0 0 1\n"      // line 4: NaN
                              "4.0 0 0 0 0 0 0 1\n"
                              "4.0 1 0 0 0 0 0 1\n"        // line 6: duplicate
                              "3.5 1 0 0 0 0 0 1\n"        // line 7: unsorted
                              "x 1 0 0 0 0 0 1\n"          // line 8: bad stamp
                              "6.0 1 0 0 0 0 0 0\n"        // line 9: zero quaternion
                              "\n"
                              "7.0 1 2 3 0 0 0 1.2\n");    // line 11: normalized
  ReadReport r;
  Result<Trajectory> t = readTumTrajectory(p, &r);
  ASSERT_TRUE(t.ok()) << t.status().message();
  ASSERT_EQ(t->size(), 3u);
  EXPECT_EQ((*t)[2].t_ns, 7'000'000'000LL);
  EXPECT_DOUBLE_EQ((*t)[2].pose.q.w(), 1.0);
  EXPECT_EQ(r.rows_accepted, 3u);
  EXPECT_EQ(r.rows_malformed, 4u);
  EXPECT_EQ(r.rows_duplicate, 1u);
  EXPECT_EQ(r.rows_unsorted, 1u);
  ASSERT_EQ(r.warnings.size(), 6u);
  EXPECT_NE(r.warnings[0].find("bad.tum:3:"), std::string::npos) << r.warnings[0];
  EXPECT_NE(r.warnings[1].find("bad.tum:4:"), std::string::npos) << r.warnings[1];
  EXPECT_NE(r.warnings[2].find("bad.tum:6:"), std::string::npos) << r.warnings[2];
  EXPECT_NE(r.warnings[2].find("duplicate"), std::string::npos);
  EXPECT_NE(r.warnings[3].find("bad.tum:7:"), std::string::npos);
  EXPECT_NE(r.warnings[3].find("earlier"), std::string::npos);
  EXPECT_NE(r.warnings[4].find("bad.tum:8:"), std::string::npos);
  EXPECT_NE(r.warnings[5].find("bad.tum:9:"), std::string::npos);
}

TEST_F(TrajectoryIoTest, MissingEmptyAndDirectoryAreErrors) {
  Result<Trajectory> t = readTumTrajectory((dir_ / "nope.tum").string());
  ASSERT_FALSE(t.ok());
  EXPECT_NE(t.status().message().find("nope.tum"), std::string::npos);
  EXPECT_NE(t.status().message().find("does not exist"), std::string::npos);
  const std::string empty = write("empty.tum", "# only a comment\n");
  Result<Trajectory> e = readTumTrajectory(empty);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.status().message().find("no valid"), std::string::npos);
  EXPECT_FALSE(readTumTrajectory(dir_.string()).ok());
  EXPECT_FALSE(readCovariance((dir_ / "nope.txt").string()).ok());
  EXPECT_FALSE(readEurocGroundTruth((dir_ / "nope.csv").string()).ok());
  EXPECT_FALSE(readGroundTruth((dir_ / "nope.csv").string()).ok());
  Result<GroundTruth> d = readGroundTruth(dir_.string());
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("state_groundtruth_estimate0"), std::string::npos);
}

// A file beyond the 1 GiB limit (docs/formats.md) is refused before a line is read, naming the
// file and the limit (a sparse file: no disk space is used); a device is refused, never read
// forever.
TEST_F(TrajectoryIoTest, OversizedFileAndDeviceAreRefusedBeforeReading) {
  constexpr std::uintmax_t kLimit = std::uintmax_t{1} << 30;
  const std::string big = write("big.tum", "1.0 0 0 0 0 0 0 1\n2.0 0 0 0 0 0 0 1\n");
  fs::resize_file(big, kLimit + 1);
  const std::string limit = std::to_string(kLimit);
  for (const Status& s : {readTumTrajectory(big).status(), readCovariance(big).status(), readStates(big).status(),
                          readEurocGroundTruth(big).status(), readGroundTruth(big).status()}) {
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.message().find(big + ": is " + std::to_string(kLimit + 1) + " bytes, more than the " +
                               limit + " bytes"),
              std::string::npos)
        << s.message();
  }
  fs::remove(big);
  Result<Trajectory> dev = readTumTrajectory("/dev/zero");
  ASSERT_FALSE(dev.ok());
  EXPECT_NE(dev.status().message().find("/dev/zero: is not a regular file"), std::string::npos)
      << dev.status().message();
}

// The streaming writers (used by `msvio run`) fail with the file's name: on open (no such
// folder) and on close when a write failed (a full device).
TEST_F(TrajectoryIoTest, StreamingWritersReportOpenAndWriteFailures) {
  const std::string missing = "/nonexistent_msvio_dir/traj.tum";
  auto bad_open = TumTrajectoryWriter::open(missing);
  ASSERT_FALSE(bad_open.ok());
  EXPECT_NE(bad_open.status().message().find(missing), std::string::npos) << bad_open.status().message();
  EXPECT_FALSE(CovarianceWriter::open(missing).ok());
  if (std::filesystem::exists("/dev/full")) {
    auto full = TumTrajectoryWriter::open("/dev/full");
    ASSERT_TRUE(full.ok());
    for (int i = 0; i < 2000; ++i) full->write({i * 1000000LL, Pose()});  // more than one buffer
    const Status s = full->close();
    EXPECT_FALSE(s.ok());
    EXPECT_NE(s.message().find("/dev/full: write failed"), std::string::npos) << s.message();
  }
  // Content: writeTumTrajectory streams through TumTrajectoryWriter (TumRoundTripIsExact).
}

TEST_F(TrajectoryIoTest, CovarianceRoundTripAndBadRows) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0, 1);
  CovarianceSeries in;
  for (int i = 0; i < 20; ++i) {
    Eigen::Matrix<double, 6, 6> A;
    for (int k = 0; k < 36; ++k) A.data()[k] = n(rng);
    StampedCovariance c;
    c.t_ns = 1'000'000'000LL * (i + 1) + 123;
    c.cov = A * A.transpose() * 1e-4;
    in.push_back(c);
  }
  const std::string p = (dir_ / "cov.txt").string();
  ASSERT_TRUE(writeCovariance(p, in).ok());
  Result<CovarianceSeries> out = readCovariance(p);
  ASSERT_TRUE(out.ok()) << out.status().message();
  ASSERT_EQ(out->size(), in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    EXPECT_EQ((*out)[i].t_ns, in[i].t_ns);
    EXPECT_EQ((*out)[i].cov, in[i].cov);  // round-trip precision, symmetric
  }
  std::string row21 = "1.0";
  for (int k = 0; k < 21; ++k) row21 += " 0.1";
  std::string neg = "2.0 -1";
  for (int k = 1; k < 21; ++k) neg += " 0";
  const std::string bad = write("bad_cov.txt", row21 + "\n" + "1.5 1 2 3\n" + neg + "\n" + row21 + "\n");
  ReadReport r;
  Result<CovarianceSeries> b = readCovariance(bad, &r);
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(b->size(), 1u);
  EXPECT_EQ(r.rows_malformed, 2u);  // wrong count, negative variance
  EXPECT_EQ(r.rows_duplicate, 1u);
  EXPECT_DOUBLE_EQ((*b)[0].cov(5, 0), 0.1);
  EXPECT_NE(r.warnings[0].find("bad_cov.txt:2:"), std::string::npos);
  EXPECT_NE(r.warnings[1].find("negative variance"), std::string::npos);
}

TEST_F(TrajectoryIoTest, EurocStateGroundTruthRealFile) {
  ReadReport r;
  Result<GroundTruth> gt = readEurocGroundTruth(kEurocGt, &r);
  ASSERT_TRUE(gt.ok()) << gt.status().message();
  EXPECT_EQ(gt->format, "euroc-state");
  EXPECT_TRUE(gt->has_rotation);
  EXPECT_EQ(gt->poses.size(), 98u);  // 99 lines minus the header
  EXPECT_EQ(gt->velocity.size(), 98u);
  EXPECT_TRUE(r.warnings.empty());
  const StampedPose& s = gt->poses.front();
  EXPECT_EQ(s.t_ns, 1403715273262142976LL);
  EXPECT_DOUBLE_EQ(s.pose.p.x(), 0.878895);
  EXPECT_DOUBLE_EQ(s.pose.p.z(), 0.948427);
  // Quaternion is stored w first: q_RS_w = 0.069433.
  const double norm = std::sqrt(0.069433 * 0.069433 + 0.824237 * 0.824237 + 0.106942 * 0.106942 + 0.551702 * 0.551702);
  EXPECT_NEAR(s.pose.q.w(), 0.069433 / norm, 1e-15);
  EXPECT_NEAR(s.pose.q.x(), -0.824237 / norm, 1e-15);
  EXPECT_NEAR(s.pose.q.z(), -0.551702 / norm, 1e-15);
  EXPECT_DOUBLE_EQ(gt->velocity.front().x(), 0.00157587);
  ASSERT_EQ(gt->gyro_bias.size(), 98u);
  ASSERT_EQ(gt->acc_bias.size(), 98u);
  EXPECT_DOUBLE_EQ(gt->gyro_bias.front().z(), 0.0770299);
  EXPECT_DOUBLE_EQ(gt->acc_bias.front().y(), 0.0659796);
  for (std::size_t i = 1; i < gt->poses.size(); ++i) EXPECT_GT(gt->poses[i].t_ns, gt->poses[i - 1].t_ns);
  // Auto-detection from the file, mav0/ and the dataset root.
  for (const std::string& p : {kEurocGt, std::string("../shared/data/euroc_v101_static/mav0"),
                              std::string("../shared/data/euroc_v101_static")}) {
    Result<GroundTruth> a = readGroundTruth(p);
    ASSERT_TRUE(a.ok()) << p << ": " << a.status().message();
    EXPECT_EQ(a->format, "euroc-state") << p;
    EXPECT_EQ(a->poses.size(), 98u);
  }
}

// states.csv reads back as an EuRoC state ground truth, exactly (round-trip doubles, ns stamps).
TEST_F(TrajectoryIoTest, StatesCsvRoundTripsThroughTheGroundTruthReader) {
  const std::string path = (dir_ / "states.csv").string();
  auto w = StateWriter::open(path);
  ASSERT_TRUE(w.ok()) << w.status().message();
  std::vector<StampedState> in;
  for (int k = 0; k < 3; ++k) {
    StampedState s;
    s.t_ns = 1403715273262142976LL + k * 100000000LL;
    s.pose = Pose(Eigen::Quaterniond(Eigen::AngleAxisd(0.3 + k, Eigen::Vector3d(1, 2, 3).normalized())),
                  Eigen::Vector3d(0.1 * k, -1.0 / 3.0, 2.5));
    s.v = Eigen::Vector3d(0.5, -0.25, 1.0 / 7.0 + k);
    s.b_w = Eigen::Vector3d(-0.002, 0.021, 0.078);
    s.b_a = Eigen::Vector3d(-0.02, 0.14, 0.09 + 1e-3 * k);
    if (k > 0) s.sigma.setConstant(0.01 * k);  // the first row has no covariance: NaN
    w->write(s);
    in.push_back(s);
  }
  ASSERT_TRUE(w->close().ok());
  ReadReport r;
  Result<GroundTruth> gt = readEurocGroundTruth(path, &r);
  ASSERT_TRUE(gt.ok()) << gt.status().message();
  EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
  EXPECT_EQ(gt->format, "msvio-states");
  ASSERT_EQ(gt->poses.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(gt->poses[k].t_ns, in[k].t_ns);
    EXPECT_EQ(gt->poses[k].pose.p, in[k].pose.p);
    EXPECT_NEAR(gt->poses[k].pose.q.angularDistance(in[k].pose.q), 0.0, 1e-15);
    EXPECT_EQ(gt->velocity[k], in[k].v);
    EXPECT_EQ(gt->gyro_bias[k], in[k].b_w);
    EXPECT_EQ(gt->acc_bias[k], in[k].b_a);
  }
  std::ifstream f(path);
  std::string header, row0;
  std::getline(f, header);
  std::getline(f, row0);
  EXPECT_NE(header.find("sigma_b_a_z"), std::string::npos);
  EXPECT_NE(row0.find(",nan"), std::string::npos) << row0;  // no covariance: said, not zero
}

// calibration.csv reads back what CalibrationWriter wrote (two cameras per keyframe); bad rows are
// skipped with file:line, a stamp must increase per camera, a file without a valid row is an error.
TEST_F(TrajectoryIoTest, CalibrationCsvRoundTripAndBadRows) {
  const std::string path = (dir_ / "calibration.csv").string();
  auto w = CalibrationWriter::open(path);
  ASSERT_TRUE(w.ok()) << w.status().message();
  std::vector<StampedCalibration> in;
  for (int k = 0; k < 2; ++k) {
    for (const char* cam : {"cam0", "cam1"}) {
      StampedCalibration c;
      c.t_ns = 1403715273262142976LL + k * 100000000LL;
      c.camera = cam;
      c.estimate.T_ic = Pose(Eigen::Quaterniond(Eigen::AngleAxisd(0.3 + k, Eigen::Vector3d(1, 2, 3).normalized())),
                             Eigen::Vector3d(0.1 * k, -1.0 / 3.0, 2.5));
      c.estimate.time_offset_s = -0.003 + 1e-5 * k;
      c.estimate.sigma << 1e-3, 2e-3, 3e-3, 1e-4, 2e-4, 3e-4, 0.0;  // time offset not estimated
      c.acc_scale = Eigen::Vector3d(1e-3, -2e-3, 0.0);
      c.acc_scale_sigma = Eigen::Vector3d::Constant(1e-4);
      c.imu_intrinsics.L_a << 1.01, 0, 0, 0.002 * k, 0.99, 0, -0.003, 0.001, 1.0 / 3.0;
      c.imu_intrinsics.L_w << 0.99, 0.001, -0.002, 0.003, 1.01, 0.004, -0.005, 0.006, 1.0 + k;
      for (int i = 0; i < kImuIntrinsicsDim; ++i) c.imu_intrinsics.sigma(i) = 1e-4 * (i + 1);
      w->write(c.t_ns, c.camera, c.estimate, c.acc_scale, c.acc_scale_sigma, c.imu_intrinsics);
      in.push_back(c);
    }
  }
  ASSERT_TRUE(w->close().ok());
  ReadReport r;
  auto rows = readCalibration(path, &r);
  ASSERT_TRUE(rows.ok()) << rows.status().message();
  EXPECT_TRUE(r.warnings.empty());
  ASSERT_EQ(rows->size(), in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    EXPECT_EQ((*rows)[i].t_ns, in[i].t_ns);
    EXPECT_EQ((*rows)[i].camera, in[i].camera);
    EXPECT_EQ((*rows)[i].estimate.T_ic.p, in[i].estimate.T_ic.p);
    EXPECT_NEAR((*rows)[i].estimate.T_ic.q.angularDistance(in[i].estimate.T_ic.q), 0.0, 1e-15);
    EXPECT_EQ((*rows)[i].estimate.time_offset_s, in[i].estimate.time_offset_s);
    EXPECT_EQ((*rows)[i].estimate.sigma, in[i].estimate.sigma);
    EXPECT_EQ((*rows)[i].acc_scale, in[i].acc_scale);
    EXPECT_EQ((*rows)[i].acc_scale_sigma, in[i].acc_scale_sigma);
    EXPECT_TRUE((*rows)[i].has_imu_intrinsics);
    EXPECT_EQ((*rows)[i].imu_intrinsics.L_a, in[i].imu_intrinsics.L_a);
    EXPECT_EQ((*rows)[i].imu_intrinsics.L_w, in[i].imu_intrinsics.L_w);
    EXPECT_EQ((*rows)[i].imu_intrinsics.sigma, in[i].imu_intrinsics.sigma);
  }
  std::ifstream f(path);
  std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const std::string bad = write("bad.csv", text + "5,cam0,0,0,0,1,0,0,0,0\n"      // line 6: 10 columns
                                                 "3000,cam0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0\n"  // q = 0
                                                 "3000,cam0,0,0,0,1,0,0,0,0,0,-1,0,0,0,0,0,0,0,0,0,0,0\n"  // σ < 0
                                                 "3000,cam0,0,0,0,1,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0\n"  // unsorted
                                                 "3000,cam2,0,0,0,1,0,0,0,0.001,nan,nan,nan,0,0,0,0,0,0,0,0,0,0\n");
  ReadReport rb;
  auto partial = readCalibration(bad, &rb);
  ASSERT_TRUE(partial.ok()) << partial.status().message();
  EXPECT_EQ(partial->size(), 5u);  // the four written rows and cam2's (its own first stamp)
  EXPECT_TRUE(std::isnan(partial->back().estimate.sigma(0)));  // "nan": no covariance
  EXPECT_FALSE(partial->back().has_imu_intrinsics);  // the 23-column format, before the IMU intrinsics
  EXPECT_EQ(partial->back().imu_intrinsics.L_w, Eigen::Matrix3d::Identity());
  EXPECT_EQ(rb.rows_malformed, 3u);
  EXPECT_EQ(rb.rows_unsorted, 1u);
  ASSERT_EQ(rb.warnings.size(), 4u);
  EXPECT_NE(rb.warnings[0].find(
                bad + ":6: expected 53 columns (calibration.csv; 23 before the IMU intrinsics), got 10"),
            std::string::npos)
      << rb.warnings[0];
  EXPECT_NE(rb.warnings[1].find(":7: quaternion norm"), std::string::npos) << rb.warnings[1];
  EXPECT_NE(rb.warnings[2].find(":8: column 12: '-1' is not a standard deviation"), std::string::npos)
      << rb.warnings[2];
  EXPECT_NE(rb.warnings[3].find(":9: time stamp"), std::string::npos) << rb.warnings[3];
  auto none = readCalibration(write("none.csv", "# header\n1,cam0,1,2\n"));
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.status().message().find("none.csv: no valid calibration.csv row"), std::string::npos)
      << none.status().message();
  auto missing = readCalibration((dir_ / "missing.csv").string());
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("missing.csv: file does not exist"), std::string::npos);
}

TEST_F(TrajectoryIoTest, EurocViconLeicaAndBadRows) {
  const std::string vicon = write("vicon.csv",
                                  "#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m],q_RS_w [],q_RS_x [],q_RS_y [],"
                                  "q_RS_z []\n"
                                  "1000,1,2,3,1,0,0,0\n"
                                  "2000,1,2,3,0,0,0,1\n"
                                  "2000,1,2,3,0,0,0,1\n"     // line 4 duplicate
                                  "3000,1,2,inf,0,0,0,1\n"   // line 5 inf
                                  "1500,1,2,3,1,0,0,0\n"     // line 6 unsorted
                                  "4000,1,2,3,1,0,0\n"       // line 7 short
                                  "4.5e3,1,2,3,1,0,0,0\n");  // line 8 non-integer stamp
  ReadReport r;
  Result<GroundTruth> v = readEurocGroundTruth(vicon, &r);
  ASSERT_TRUE(v.ok()) << v.status().message();
  EXPECT_EQ(v->format, "euroc-vicon");
  EXPECT_TRUE(v->has_rotation);
  EXPECT_TRUE(v->velocity.empty());
  ASSERT_EQ(v->poses.size(), 2u);
  EXPECT_DOUBLE_EQ(v->poses[1].pose.q.z(), 1.0);  // (w, x, y, z) = (0, 0, 0, 1)
  EXPECT_EQ(r.rows_duplicate, 1u);
  EXPECT_EQ(r.rows_unsorted, 1u);
  EXPECT_EQ(r.rows_malformed, 3u);
  EXPECT_NE(r.warnings.back().find("vicon.csv:8:"), std::string::npos);

  const std::string leica = write("leica.csv",
                                  "#timestamp [ns],p_RS_R_x [m],p_RS_R_y [m],p_RS_R_z [m]\n"
                                  "1000,1,2,3\n2000,1.5,2,3\n");
  Result<GroundTruth> l = readGroundTruth(leica);
  ASSERT_TRUE(l.ok()) << l.status().message();
  EXPECT_EQ(l->format, "euroc-leica");
  EXPECT_FALSE(l->has_rotation);
  ASSERT_EQ(l->poses.size(), 2u);
  EXPECT_DOUBLE_EQ(l->poses[1].pose.p.x(), 1.5);
  // Header-less EuRoC rows are detected by column count; TUM by the blank-separated stamp.
  const std::string bare = write("bare.csv", "1000,1,2,3\n2000,1,2,3\n");
  Result<GroundTruth> b = readGroundTruth(bare);
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(b->format, "euroc-leica");
  const std::string tum = write("gt.txt", "# tum\n1.0 1 2 3 0 0 0 1\n2.0 1 2 3 0 0 0 1\n");
  Result<GroundTruth> tg = readGroundTruth(tum);
  ASSERT_TRUE(tg.ok());
  EXPECT_EQ(tg->format, "tum");
  EXPECT_EQ(tg->poses[1].t_ns, 2'000'000'000LL);
}

}  // namespace
}  // namespace msvio::io
