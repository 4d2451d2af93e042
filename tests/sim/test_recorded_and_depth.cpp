// Recorded trajectories (a GT file smoothed into a C2 spline), recorded IMU streams (the real
// EuRoC V1_01 excerpt re-rendered with its own IMU samples) and the depth-sensor model.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "msvio/core/so3.h"
#include "msvio/io/euroc_reader.h"
#include "msvio/io/trajectory_io.h"
#include "msvio/sim/dataset.h"
#include "msvio/sim/random.h"
#include "msvio/sim/recorded_imu.h"

namespace msvio::sim {
namespace {
namespace fs = std::filesystem;

TEST(RecordedTrajectory, SmoothedSplineRecoversPoseVelocityAndRates) {
  // A known smooth flight, sampled at 200 Hz with 1 mm / 1 mrad noise, written as TUM.
  const auto truth = makeLissajousTrajectory({0, 0, 1.2}, {1.0, 1.0, 0.3}, 0.1, 20, 0.8, 0.1);
  Trajectory tum;
  Rng rng(5);
  for (int k = 0; k <= 4000; ++k) {
    const double t = k * 0.005;
    KinematicState s = truth->evaluate(t);
    Pose p = s.T_wb;
    p.p += 1e-3 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
    p.q = (p.q * expQuat(Eigen::Vector3d(1e-3 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal())))).normalized();
    tum.push_back({1'000'000'000 + fromSec(t), p});
  }
  const fs::path dir = fs::path(MSVIO_BINARY_DIR) / "sim_test_tmp";
  fs::create_directories(dir);
  const std::string file = (dir / "recorded.tum").string();
  ASSERT_TRUE(io::writeTumTrajectory(file, tum).ok());
  TrajectorySpec spec;
  spec.type = "recorded";
  spec.file = file;
  spec.smoothing_s = 0.1;
  auto traj = buildTrajectory(spec, 100.0);
  ASSERT_TRUE(traj.ok()) << traj.status().message();
  EXPECT_NEAR((*traj)->endTime(), 20.0, 1e-9);
  double ep = 0, ev = 0, ea = 0, er = 0, ew = 0, ea2 = 0;
  int n = 0;
  for (double t = 1.0; t < 19.0; t += 0.137) {
    const KinematicState a = (*traj)->evaluate(t), b = truth->evaluate(t);
    ep = std::max(ep, (a.T_wb.p - b.T_wb.p).norm());
    ev = std::max(ev, (a.v_w - b.v_w).norm());
    ea = std::max(ea, (a.a_w - b.a_w).norm());
    ea2 += (a.a_w - b.a_w).squaredNorm();
    ++n;
    er = std::max(er, logQuat(Eigen::Quaterniond(a.T_wb.q.conjugate() * b.T_wb.q)).norm());
    ew = std::max(ew, (a.omega_b - b.omega_b).norm());
  }
  const double ea_rms = std::sqrt(ea2 / n);
  std::printf("recorded vs truth (max): pos %.2g m, vel %.2g m/s, acc %.2g m/s^2 (rms %.2g), rot %.2g rad, "
              "gyro %.2g rad/s\n", ep, ev, ea, ea_rms, er, ew);
  // Derivatives usable for IMU simulation (speeds ~0.6 m/s, accelerations ~0.5 m/s^2, rates
  // ~0.5 rad/s). The acceleration error is the position noise through a second difference over
  // 0.1 s knots: ~0.06 m/s^2 rms per axis for 1 mm noise (measured 0.10 m/s^2 rms 3-D, 0.21 max).
  EXPECT_LT(ep, 3e-3);
  EXPECT_LT(ev, 0.02);
  EXPECT_LT(ea_rms, 0.15);  // measured 0.10
  EXPECT_LT(ea, 0.3);
  EXPECT_LT(er, 3e-3);
  EXPECT_LT(ew, 0.05);
}

const std::string kRealImu = "../shared/data/euroc_v101_static/mav0/imu0/data.csv";
const std::string kRealGt = "../shared/data/euroc_v101_static/mav0/state_groundtruth_estimate0/data.csv";

/// The recorded-flight scenario, made cheap: small textures, 4 Hz cameras, no landmarks.
Scenario recordedScenario() {
  auto sc = loadScenario(std::string(MSVIO_SOURCE_DIR) + "/scenarios/euroc_v101_recorded.yaml");
  EXPECT_TRUE(sc.ok()) << sc.status().message();
  for (TextureSpec* t : {&sc->opts.scene.floor, &sc->opts.scene.walls, &sc->opts.scene.ceiling,
                         &sc->opts.scene.clutter, &sc->opts.scene.backdrop}) {
    t->size = 256;
  }
  for (CameraSpec& c : sc->cameras) c.rate_hz = 4.0;
  sc->opts.landmarks.enabled = false;
  return *sc;
}

TEST(RecordedImu, RealFlightSamplesAreCopiedAndMatchTheRecordedTrajectory) {
  const Scenario sc = recordedScenario();
  ASSERT_FALSE(sc.opts.imu.recorded.empty());
  const fs::path out = fs::path(MSVIO_BINARY_DIR) / "sim_test_tmp" / "recorded_imu";
  fs::remove_all(out);
  auto stats = writeSimDataset(sc, out.string());
  ASSERT_TRUE(stats.ok()) << stats.status().message();
  auto in = readImuCsv(kRealImu);
  ASSERT_TRUE(in.ok()) << in.status().message();
  auto reader = openEuroc(out.string());
  ASSERT_TRUE(reader.ok()) << reader.status().message();
  EXPECT_EQ(reader->warnings().size(), 0u) << reader->warningSummary();
  // Every recorded sample lies within the 4.85 s ground-truth span: all 971 are copied, with the
  // original stamps (time_origin_ns = the ground truth's first stamp) and bit-identical values.
  const std::vector<ImuSample>& got = reader->imuSamples();
  ASSERT_EQ(got.size(), in->size());
  EXPECT_EQ(stats->imu_samples, 971);
  for (size_t i = 0; i < got.size(); ++i) {
    ASSERT_EQ(got[i].t_ns, (*in)[i].t_ns) << i;
    ASSERT_EQ(got[i].gyro, (*in)[i].gyro) << i;
    ASSERT_EQ(got[i].acc, (*in)[i].acc) << i;
  }
  ASSERT_TRUE(reader->imu().has_value());
  EXPECT_NEAR(reader->imu()->rate_hz, 200.0, 0.1);  // the file's median spacing
  // Ground truth at the IMU stamps, with the recorded biases (linearly interpolated).
  const RecordedBiases b_out = readEurocStateBiases((out / "mav0/state_groundtruth_estimate0/data.csv").string());
  const RecordedBiases b_in = readEurocStateBiases(kRealGt);
  ASSERT_EQ(b_out.t_ns.size(), got.size());
  ASSERT_GE(b_in.t_ns.size(), 90u);
  EXPECT_EQ(b_out.gyro.front(), b_in.gyro.front());
  EXPECT_EQ(b_out.acc.back(), b_in.acc.back());
  // Consistency of the real IMU with the smoothed recorded trajectory (same clock, IMU = body):
  // specific force and rate predicted from the spline vs measurement − bias. The excerpt is a
  // near-static start dominated by motor vibration (raw spread ~0.77 m/s^2, ~0.05 rad/s rms), so
  // the check is on the mean residual (frame, gravity and clock consistency) and on the residual
  // spread not exceeding the raw measurement spread (the prediction explains the mean).
  auto traj = buildTrajectory(sc.opts.trajectory, sc.opts.duration_s);
  ASSERT_TRUE(traj.ok());
  const Timestamp t0 = sc.opts.time_origin_ns;
  Eigen::Vector3d ra = Eigen::Vector3d::Zero(), rw = Eigen::Vector3d::Zero(), ma = Eigen::Vector3d::Zero(),
                  mw = Eigen::Vector3d::Zero();
  double ea = 0, ew = 0, fa = 0;
  const double n = static_cast<double>(got.size());
  for (const ImuSample& m : got) {
    Eigen::Vector3d f, w, bg, ba;
    idealImu((*traj)->evaluate(toSec(m.t_ns - t0)), sc.opts.imu, &f, &w);
    b_in.at(m.t_ns, &bg, &ba);
    ra += (m.acc - ba - f) / n;
    rw += (m.gyro - bg - w) / n;
    ea += (m.acc - ba - f).squaredNorm() / n;
    ew += (m.gyro - bg - w).squaredNorm() / n;
    ma += m.acc / n;
    mw += m.gyro / n;
    fa += f.norm() / n;
  }
  double sa = 0, sw = 0;  // raw spread about the sample mean
  for (const ImuSample& m : got) {
    sa += (m.acc - ma).squaredNorm() / n;
    sw += (m.gyro - mw).squaredNorm() / n;
  }
  std::printf("recorded IMU - prediction: mean acc %.4f m/s^2, gyro %.5f rad/s; rms acc %.3f (raw %.3f), "
              "gyro %.4f (raw %.4f); |f| %.4f\n", ra.norm(), rw.norm(), std::sqrt(ea), std::sqrt(sa), std::sqrt(ew),
              std::sqrt(sw), fa);
  EXPECT_NEAR(fa, 9.81, 0.02);  // gravity seen through the recorded attitude
  EXPECT_LT(ra.norm(), 0.1);
  EXPECT_LT(rw.norm(), 0.005);
  EXPECT_LT(std::sqrt(ea), 1.05 * std::sqrt(sa));
  EXPECT_LT(std::sqrt(ew), 1.05 * std::sqrt(sw));
  // Images were rendered for the real flight: 4 Hz over 4.85 s, both cameras.
  ASSERT_EQ(reader->cameras().size(), 2u);
  for (int c = 0; c < 2; ++c) {
    ASSERT_EQ(reader->imageTimes(c).size(), 20u);
    EXPECT_EQ(reader->imageTimes(c).front(), t0);
    const cv::Mat img = cv::imread((out / "mav0" / reader->cameras()[c].name / "data" /
                                    (std::to_string(reader->imageTimes(c).back()) + ".png")).string(),
                                   cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(img.empty());
    cv::Scalar mean, sd;
    cv::meanStdDev(img, mean, sd);
    EXPECT_GT(sd[0], 5.0);
  }
}

TEST(RecordedImu, MissingMalformedAndShortFilesAreClearErrors) {
  const fs::path dir = fs::path(MSVIO_BINARY_DIR) / "sim_test_tmp" / "recorded_imu_bad";
  fs::remove_all(dir);
  fs::create_directories(dir);
  Scenario sc = recordedScenario();
  sc.cameras.clear();
  auto fails = [&](const std::string& imu_file) {
    sc.opts.imu.recorded = imu_file;
    auto r = writeSimDataset(sc, (dir / "out").string());
    EXPECT_FALSE(r.ok());
    return r.ok() ? std::string() : r.status().message();
  };
  // Missing.
  std::string msg = fails((dir / "nope.csv").string());
  EXPECT_NE(msg.find("cannot open recorded IMU file"), std::string::npos) << msg;
  EXPECT_NE(msg.find("nope.csv"), std::string::npos) << msg;
  // Malformed: a non-number on line 3, a short row on line 4 of another file.
  {
    std::ofstream f(dir / "bad_number.csv");
    f << "#timestamp [ns],w_x,w_y,w_z,a_x,a_y,a_z\n1403715273262142976,0,0,0,0,0,9.8\n1403715273267142912,0,x,0,0,0,9.8\n";
  }
  msg = fails((dir / "bad_number.csv").string());
  EXPECT_NE(msg.find("bad_number.csv:3: column 3 'x' is not a finite number"), std::string::npos) << msg;
  {
    std::ofstream f(dir / "bad_columns.csv");
    f << "# header\n1,0,0,0,0,0,9.8\n2,0,0,0,0,0,9.8\n3,0,0,0,0,0\n";
  }
  msg = fails((dir / "bad_columns.csv").string());
  EXPECT_NE(msg.find("bad_columns.csv:4: expected 7 columns"), std::string::npos) << msg;
  {
    std::ofstream f(dir / "unsorted.csv");
    f << "5,0,0,0,0,0,9.8\n4,0,0,0,0,0,9.8\n";
  }
  msg = fails((dir / "unsorted.csv").string());
  EXPECT_NE(msg.find("unsorted.csv:2: time stamp 4 is not later"), std::string::npos) << msg;
  // Too short: the first 500 real samples (2.5 s) do not cover the 4.85 s trajectory.
  {
    std::ifstream in(kRealImu);
    std::ofstream f(dir / "short.csv");
    std::string line;
    for (int i = 0; i < 501 && std::getline(in, line); ++i) f << line << '\n';
  }
  msg = fails((dir / "short.csv").string());
  EXPECT_NE(msg.find("covers trajectory time [0.000, 2.495] s, but the dataset spans [0, 4.850] s"),
            std::string::npos) << msg;
  // The same file is fine for a 2 s dataset, and a gap of 20 periods is reported with its time.
  sc.opts.duration_s = 2.0;
  sc.opts.imu.recorded = (dir / "short.csv").string();
  auto ok = writeSimDataset(sc, (dir / "out").string());
  ASSERT_TRUE(ok.ok()) << ok.status().message();
  EXPECT_EQ(ok->imu_samples, 401);
  auto all = readImuCsv(kRealImu);
  ASSERT_TRUE(all.ok());
  all->erase(all->begin() + 100, all->begin() + 120);
  auto gap = recordedImuWindow(*all, all->front().t_ns, fromSec(2.0), "gap.csv");
  ASSERT_FALSE(gap.ok());
  EXPECT_NE(gap.status().message().find("gap of 0.105 s after trajectory time 0.495 s"), std::string::npos)
      << gap.status().message();
}

TEST(DepthModel, RangeLimitsNoiseGrowthAndHoles) {
  cv::Mat z(200, 200, CV_32FC1);
  for (int y = 0; y < 200; ++y) {
    for (int x = 0; x < 200; ++x) z.at<float>(y, x) = x < 100 ? 1.0f : 4.0f;  // a step at x = 100
  }
  z.at<float>(5, 5) = 0.05f;   // closer than min_range
  z.at<float>(6, 6) = 12.0f;   // beyond max_range
  DepthSpec spec;
  spec.hole_fraction = 0.02;
  cv::Mat d;
  depthSensorModel(z, spec, 3, &d);
  ASSERT_EQ(d.type(), CV_16UC1);
  EXPECT_EQ(d.at<uint16_t>(5, 5), 0);
  EXPECT_EQ(d.at<uint16_t>(6, 6), 0);
  EXPECT_EQ(d.at<uint16_t>(50, 99), 0);   // flying pixels at the discontinuity
  EXPECT_EQ(d.at<uint16_t>(50, 100), 0);
  // Noise σ = c z²: 2 mm at 1 m, 32 mm at 4 m (within 10 %); holes ≈ 2 %.
  auto stats = [&](int x0, int x1, double zt, double* sd, double* holes) {
    double s = 0, s2 = 0;
    int n = 0, h = 0;
    for (int y = 10; y < 200; ++y) {
      for (int x = x0; x < x1; ++x) {
        const int v = d.at<uint16_t>(y, x);
        if (v == 0) {
          ++h;
          continue;
        }
        const double e = v * spec.scale_m - zt;
        s += e;
        s2 += e * e;
        ++n;
      }
    }
    *sd = std::sqrt(s2 / n - (s / n) * (s / n));
    *holes = static_cast<double>(h) / (h + n);
  };
  double sd1, h1, sd4, h4;
  stats(10, 90, 1.0, &sd1, &h1);
  stats(110, 190, 4.0, &sd4, &h4);
  // At 1 m the 1 mm quantization adds 1/12 mm² of variance.
  EXPECT_NEAR(std::sqrt(sd1 * sd1 - 1e-6 / 12), 0.002, 0.0003);
  EXPECT_NEAR(sd4, 0.032, 0.0032);
  EXPECT_NEAR(h1, 0.02, 0.005);
  EXPECT_NEAR(h4, 0.02, 0.005);
}

}  // namespace
}  // namespace msvio::sim
