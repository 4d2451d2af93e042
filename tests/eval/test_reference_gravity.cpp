#include "msvio/eval/reference_gravity.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "msvio/core/so3.h"
#include "msvio/eval/eval_files.h"
#include "msvio/eval/report.h"
#include "msvio/io/euroc_writer.h"
#include "msvio/io/trajectory_io.h"

namespace msvio::eval {
namespace {

constexpr double kDeg = M_PI / 180.0;

/// A levelled flight: position, its second derivative and attitude in closed form. The IMU is
/// mounted x-up (EuRoC's V1 mounting) so gravity falls on its x axis.
struct Flight {
  static Eigen::Vector3d position(double t) {
    return {1.5 * std::sin(0.5 * t), 1.0 * std::sin(0.7 * t + 1.0), 1.0 + 0.3 * std::sin(0.9 * t)};
  }
  static Eigen::Vector3d acceleration(double t) {
    return {-1.5 * 0.25 * std::sin(0.5 * t), -1.0 * 0.49 * std::sin(0.7 * t + 1.0), -0.3 * 0.81 * std::sin(0.9 * t)};
  }
  static Eigen::Matrix3d attitude(double t) {
    const Eigen::Matrix3d x_up = expSO3(Eigen::Vector3d(0.0, -M_PI / 2 + 0.4, 0.0));
    return expSO3(Eigen::Vector3d(0.3 * std::sin(0.6 * t), 0.25 * std::sin(0.8 * t + 0.5), 0.8 * std::sin(0.3 * t))) *
           x_up;
  }
};

struct Recording {
  Trajectory gt;              ///< in the tilted reference frame
  std::vector<ImuSample> imu;  ///< specific force of the levelled flight, with bias and noise
};

/// The flight seen by a reference frame tilted by R_ref_level (the ground truth), with an IMU at
/// 200 Hz (bias b_a, white noise sigma_acc) and the ground truth at 100 Hz.
Recording record(const Eigen::Matrix3d& R_ref_level, const Eigen::Vector3d& b_a, double sigma_acc, double duration,
                 std::uint64_t seed) {
  const Eigen::Vector3d g(0.0, 0.0, -9.81);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  Recording r;
  for (Timestamp t = 0; t <= static_cast<Timestamp>(duration * 1e9); t += 10'000'000) {
    const double s = t * 1e-9;
    r.gt.push_back({t, Pose(Eigen::Quaterniond(R_ref_level * Flight::attitude(s)).normalized(),
                            R_ref_level * Flight::position(s))});
  }
  for (Timestamp t = 0; t <= static_cast<Timestamp>(duration * 1e9); t += 5'000'000) {
    const double s = t * 1e-9;
    ImuSample m;
    m.t_ns = t;
    m.acc = Flight::attitude(s).transpose() * (Flight::acceleration(s) - g) + b_a +
            sigma_acc * Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    r.imu.push_back(m);
  }
  return r;
}

TEST(ReferenceGravity, RecoversATiltedReferenceFrameAndTheAccelerometerBias) {
  // A Vicon-like frame tilted 0.3° about a horizontal axis and turned 40° about the vertical.
  const Eigen::Matrix3d R_ref_level =
      expSO3(Eigen::Vector3d(0.0, 0.0, 40.0 * kDeg)) * expSO3(Eigen::Vector3d(0.6, 0.8, 0.0) * (0.3 * kDeg));
  const Eigen::Vector3d b_a(-0.02, 0.14, 0.09);
  const Recording r = record(R_ref_level, b_a, 0.02, 60.0, 3);
  Result<ReferenceGravity> g = estimateReferenceGravity(r.gt, r.imu, {});
  ASSERT_TRUE(g.ok()) << g.status().message();
  EXPECT_NEAR(g->tilt_deg, 0.3, 0.01);
  EXPECT_LT(g->tilt_sigma_deg, 0.01);
  EXPECT_LT((g->acc_bias - b_a).norm(), 0.01);
  EXPECT_NEAR(g->gravity.norm(), 9.81, 0.02);
  EXPECT_GE(g->windows, 100);
  // R_level undoes the tilt and adds no turn about the vertical: R_level R_ref_level is a turn about z
  // (the reference's own heading, which a 4-DOF alignment handles), its tilt below 0.01°.
  const Eigen::Matrix3d residual = g->R_level * R_ref_level;
  EXPECT_LT(std::acos(std::clamp(residual(2, 2), -1.0, 1.0)), 0.01 * kDeg);
  const Eigen::Matrix3d R_turn_true = expSO3(Eigen::Vector3d(0.0, 0.0, 40.0 * kDeg));
  EXPECT_LT(logSO3(residual * R_turn_true.transpose()).norm(), 0.01 * kDeg);  // minimal: no added heading

  io::GroundTruth gt;
  gt.poses = r.gt;
  gt.velocity.assign(r.gt.size(), Eigen::Vector3d(1.0, 0.0, 0.0));
  levelGroundTruth(g->R_level, &gt);
  for (std::size_t k = 0; k < gt.poses.size(); k += 97) {
    const double s = gt.poses[k].t_ns * 1e-9;
    const Eigen::Matrix3d R_turn = g->R_level * R_ref_level;  // ≈ the 40° turn
    EXPECT_LT((gt.poses[k].pose.p - R_turn * Flight::position(s)).norm(), 1e-3 * (1.0 + Flight::position(s).norm()));
    EXPECT_LT(logSO3(gt.poses[k].pose.R().transpose() * R_turn * Flight::attitude(s)).norm(), 1e-9);
  }
  EXPECT_LT((gt.velocity[0] - g->R_level * Eigen::Vector3d(1.0, 0.0, 0.0)).norm(), 1e-12);
}

TEST(ReferenceGravity, ALevelReferenceStaysLevel) {
  const Recording r = record(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.1, -0.05, 0.2), 0.02, 40.0, 5);
  Result<ReferenceGravity> g = estimateReferenceGravity(r.gt, r.imu, {});
  ASSERT_TRUE(g.ok()) << g.status().message();
  EXPECT_LT(g->tilt_deg, 0.01);
}

TEST(ReferenceGravity, RefusesWhatItCannotMeasure) {
  const Recording r = record(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero(), 0.02, 40.0, 7);
  // Too short for six windows.
  std::vector<ImuSample> short_imu(r.imu.begin(), r.imu.begin() + 700);
  EXPECT_FALSE(estimateReferenceGravity(r.gt, short_imu, {}).ok());
  // A body that never rotates: gravity and bias cannot be told apart.
  Recording still = r;
  for (StampedPose& s : still.gt) s.pose.q = Eigen::Quaterniond::Identity();
  for (ImuSample& m : still.imu) {
    m.acc = Flight::acceleration(m.t_ns * 1e-9) - Eigen::Vector3d(0.0, 0.0, -9.81);
  }
  Result<ReferenceGravity> no_rotation = estimateReferenceGravity(still.gt, still.imu, {});
  ASSERT_FALSE(no_rotation.ok());
  EXPECT_NE(no_rotation.status().message().find("not separable"), std::string::npos);
  // An IMU that is not the one of this ground truth (its readings turned 20° about an axis normal to
  // gravity): its fit needs a 2.9 m/s² bias, refused by max_acc_bias.
  Recording wrong = r;
  for (ImuSample& m : wrong.imu) m.acc = expSO3(Eigen::Vector3d(0.0, 20.0 * kDeg, 0.0)) * m.acc;
  Result<ReferenceGravity> mismatch = estimateReferenceGravity(wrong.gt, wrong.imu, {});
  ASSERT_FALSE(mismatch.ok());
  EXPECT_NE(mismatch.status().message().find("bias"), std::string::npos);
  // An IMU gap inside every window.
  Recording gappy = r;
  gappy.imu.erase(std::remove_if(gappy.imu.begin(), gappy.imu.end(),
                                 [](const ImuSample& m) { return (m.t_ns / 1'000'000) % 500 < 100; }),
                  gappy.imu.end());
  EXPECT_FALSE(estimateReferenceGravity(gappy.gt, gappy.imu, {}).ok());
  ReferenceGravityOptions bad;
  bad.window = -1.0;
  EXPECT_FALSE(estimateReferenceGravity(r.gt, r.imu, bad).ok());
}

// Through the files, as `msvio eval --level-with-imu DATASET` does: an EuRoC folder with imu0/ and
// state_groundtruth_estimate0/ in a frame tilted 0.3°, and an estimate that is the level flight.
// Levelled, the estimate's attitude error is only its turn (removed by the 4-DOF alignment);
// unlevelled it keeps the 0.3° tilt. A missing dataset and a vicon0 ground truth are refused.
TEST(ReferenceGravity, EvaluateFilesLevelsTheGroundTruthWithTheDatasetsImu) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(MSVIO_BINARY_DIR) / "test_tmp" / "eval_reference_gravity";
  fs::remove_all(dir);
  const Eigen::Matrix3d R_ref_level = expSO3(Eigen::Vector3d(0.3 * kDeg, 0.0, 0.0));
  const Recording r = record(R_ref_level, Eigen::Vector3d(0.05, -0.1, 0.08), 0.02, 40.0, 11);
  {
    auto w = EurocWriter::create((dir / "dataset").string());
    ASSERT_TRUE(w.ok()) << w.status().message();
    ASSERT_TRUE(w->setImu(ImuCalibration{}).ok());
    for (const ImuSample& m : r.imu) ASSERT_TRUE(w->writeImu(m).ok());
    for (const StampedPose& p : r.gt) {
      GroundTruthState g;
      g.t_ns = p.t_ns;
      g.T_wb = p.pose;
      ASSERT_TRUE(w->writeGroundTruth(g).ok());
    }
    ASSERT_TRUE(w->close().ok());
  }
  Trajectory est;  // the level flight, 10 Hz
  for (std::size_t k = 0; k < r.gt.size(); k += 10) {
    const double t = r.gt[k].t_ns * 1e-9;
    est.push_back({r.gt[k].t_ns, Pose(Eigen::Quaterniond(Flight::attitude(t)).normalized(), Flight::position(t))});
  }
  ASSERT_TRUE(io::writeTumTrajectory((dir / "est.tum").string(), est).ok());
  ReportInputs in;
  in.est_path = (dir / "est.tum").string();
  in.gt_path = (dir / "dataset").string();
  Result<FileEvaluation> raw = evaluateFiles(in, EvalOptions{});
  ASSERT_TRUE(raw.ok()) << raw.status().message();
  in.level_imu_dataset = (dir / "dataset").string();
  Result<FileEvaluation> levelled = evaluateFiles(in, EvalOptions{});
  ASSERT_TRUE(levelled.ok()) << levelled.status().message();
  ASSERT_TRUE(levelled->result.reference_gravity.has_value());
  EXPECT_NEAR(levelled->result.reference_gravity->tilt_deg, 0.3, 0.02);
  EXPECT_NEAR(raw->result.ate.rotation.rmse, 0.3, 0.02);
  EXPECT_LT(levelled->result.ate.rotation.rmse, 0.02);
  EXPECT_NE(formatTable(levelled->result).find("levelled by the IMU's gravity"), std::string::npos);
  EXPECT_NE(toJson(levelled->result, levelled->inputs, false).find("\"reference_gravity\""), std::string::npos);
  // Bad inputs: a dataset that is not there, and a ground truth of another frame (vicon0).
  in.level_imu_dataset = (dir / "missing").string();
  Result<FileEvaluation> missing = evaluateFiles(in, EvalOptions{});
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("missing"), std::string::npos) << missing.status().message();
  fs::create_directories(dir / "vicon0");
  {
    std::ofstream v(dir / "vicon0" / "data.csv");
    v << "#timestamp [ns],p_x,p_y,p_z,q_w,q_x,q_y,q_z\n";
    for (const StampedPose& p : r.gt) {
      v << p.t_ns << "," << p.pose.p.x() << "," << p.pose.p.y() << "," << p.pose.p.z() << "," << p.pose.q.w() << ","
        << p.pose.q.x() << "," << p.pose.q.y() << "," << p.pose.q.z() << "\n";
    }
  }
  in.gt_path = (dir / "vicon0" / "data.csv").string();
  in.level_imu_dataset = (dir / "dataset").string();
  Result<FileEvaluation> vicon = evaluateFiles(in, EvalOptions{});
  ASSERT_FALSE(vicon.ok());
  EXPECT_NE(vicon.status().message().find("IMU's pose"), std::string::npos) << vicon.status().message();
  fs::remove_all(dir);
}

}  // namespace
}  // namespace msvio::eval
