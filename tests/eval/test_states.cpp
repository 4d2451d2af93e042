// compareStates: velocity and bias estimates (states.csv) against a ground truth with biases.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "msvio/eval/eval_files.h"
#include "msvio/eval/states.h"
#include "msvio/io/trajectory_io.h"

namespace msvio::eval {
namespace {

io::GroundTruth groundTruth() {
  io::GroundTruth gt;
  gt.format = "euroc-state";
  for (int k = 0; k <= 200; ++k) {  // 20 s at 10 Hz
    const double t = 0.1 * k;
    gt.poses.push_back({fromSec(100.0 + t), Pose()});
    gt.velocity.emplace_back(std::cos(t), std::sin(t), 0.1);
    gt.gyro_bias.emplace_back(0.001 * t, -0.002, 0.078);
    gt.acc_bias.emplace_back(-0.02, 0.14, 0.09 + 0.001 * t);
  }
  return gt;
}

// Errors drawn from the stated σ: RMS ≈ σ and the diagonal NEES ≈ 3 (1 for the speed).
TEST(States, ErrorsDrawnFromSigmaGiveRmsSigmaAndNeesDof) {
  const io::GroundTruth gt = groundTruth();
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<io::StampedState> st;
  const double s_ba = 0.03, s_bw = 0.001, s_v = 0.02;
  for (int k = 0; k < 4000; ++k) {
    const double t = 0.005 * k;  // 20 s at 200 Hz, between the ground-truth samples
    io::StampedState s;
    s.t_ns = fromSec(100.0 + t);
    const Eigen::Vector3d v(std::cos(t), std::sin(t), 0.1);
    const Eigen::Vector3d dir = v.normalized();
    s.v = v + s_v * n(rng) * dir;  // speed error along v only
    s.b_w = Eigen::Vector3d(0.001 * t, -0.002, 0.078) + s_bw * Eigen::Vector3d(n(rng), n(rng), n(rng));
    s.b_a = Eigen::Vector3d(-0.02, 0.14, 0.09 + 0.001 * t) + s_ba * Eigen::Vector3d(n(rng), n(rng), n(rng));
    s.sigma << Eigen::Vector3d::Constant(0.1), Eigen::Vector3d::Constant(0.01), Eigen::Vector3d::Constant(s_v),
        Eigen::Vector3d::Constant(s_bw), Eigen::Vector3d::Constant(s_ba);
    st.push_back(s);
  }
  auto c = compareStates(st, gt, 0.0);
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_GE(c->t.size(), 3990u);  // the last sample beyond the ground truth's end is left out
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(c->acc_bias.rmse(k), s_ba, 0.1 * s_ba);
    EXPECT_NEAR(c->gyro_bias.rmse(k), s_bw, 0.1 * s_bw);
  }
  EXPECT_NEAR(c->acc_bias.nees_diagonal, 3.0, 0.25);
  EXPECT_NEAR(c->gyro_bias.nees_diagonal, 3.0, 0.25);
  EXPECT_NEAR(c->speed.rmse.x(), s_v, 0.1 * s_v);
  EXPECT_NEAR(c->speed.nees_diagonal, 1.0, 0.15);
  // A time offset that moves every state outside the ground truth: an error, not an empty result.
  EXPECT_FALSE(compareStates(st, gt, 1000.0).ok());
  // A ground truth without biases (vicon0, TUM) is refused with a reason.
  io::GroundTruth poses_only = gt;
  poses_only.acc_bias.clear();
  auto refused = compareStates(st, poses_only, 0.0);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find("biases"), std::string::npos) << refused.status().message();
}

// Through the files, as `msvio eval --states` does: states.csv round trip, report sections.
TEST(States, EvaluateFilesReadsStatesAndReportsThem) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(MSVIO_BINARY_DIR) / "test_tmp" / "eval_states";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const io::GroundTruth gt = groundTruth();
  auto w = io::StateWriter::open((dir / "states.csv").string());
  ASSERT_TRUE(w.ok());
  Trajectory est;
  for (std::size_t k = 0; k < gt.poses.size(); ++k) {
    io::StampedState s;
    s.t_ns = gt.poses[k].t_ns;
    s.v = gt.velocity[k];
    s.b_w = gt.gyro_bias[k] + Eigen::Vector3d(0.001, 0, 0);
    s.b_a = gt.acc_bias[k] + Eigen::Vector3d(0, 0.02, 0);
    if (k > 0) s.sigma.setConstant(0.01);
    w->write(s);
    est.push_back({s.t_ns, Pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.1 * k, 0, 0))});
  }
  ASSERT_TRUE(w->close().ok());
  io::GroundTruth gt_moving = gt;
  for (std::size_t k = 0; k < gt.poses.size(); ++k) gt_moving.poses[k].pose.p = est[k].pose.p;
  // Ground truth as an EuRoC state file: write it with the same writer (17 leading columns).
  auto gw = io::StateWriter::open((dir / "gt.csv").string());
  ASSERT_TRUE(gw.ok());
  for (std::size_t k = 0; k < gt.poses.size(); ++k) {
    io::StampedState s;
    s.t_ns = gt.poses[k].t_ns;
    s.pose = gt_moving.poses[k].pose;
    s.v = gt.velocity[k];
    s.b_w = gt.gyro_bias[k];
    s.b_a = gt.acc_bias[k];
    gw->write(s);
  }
  ASSERT_TRUE(gw->close().ok());
  ASSERT_TRUE(io::writeTumTrajectory((dir / "est.tum").string(), est).ok());
  ReportInputs in;
  in.est_path = (dir / "est.tum").string();
  in.gt_path = (dir / "gt.csv").string();
  in.states_path = (dir / "states.csv").string();
  auto fe = evaluateFiles(in, EvalOptions{});
  ASSERT_TRUE(fe.ok()) << fe.status().message();
  ASSERT_TRUE(fe->result.states.has_value());
  EXPECT_NEAR(fe->result.states->gyro_bias.rmse.x(), 0.001, 1e-12);
  EXPECT_NEAR(fe->result.states->acc_bias.rmse.y(), 0.02, 1e-12);
  EXPECT_EQ(fe->result.states->acc_bias.nees_count, static_cast<int>(gt.poses.size()) - 1);  // first row: nan
  EXPECT_NE(formatTable(fe->result).find("acc bias"), std::string::npos);
  EXPECT_NE(toHtml(fe->result, fe->inputs).find("bias-a1"), std::string::npos);
  EXPECT_NE(toJson(fe->result, fe->inputs, false).find("\"gyro_bias\""), std::string::npos);
}

}  // namespace
}  // namespace msvio::eval
