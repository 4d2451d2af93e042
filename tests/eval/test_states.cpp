// compareStates: velocity and bias estimates (states.csv) against a ground truth with biases.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>

#include <Eigen/Geometry>

#include "msvio/eval/eval_files.h"
#include "msvio/eval/report.h"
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
  EXPECT_NE(toHtml(fe->result, fe->inputs).find("state-a1"), std::string::npos);
  EXPECT_NE(toJson(fe->result, fe->inputs, false).find("\"gyro_bias\""), std::string::npos);
  // The velocity block through the trajectory's alignment (identity here: the estimate is the
  // ground truth's path): exact.
  ASSERT_EQ(fe->result.states->velocity.estimate.size(), gt.poses.size());
  EXPECT_LT(fe->result.states->velocity.rmse.norm(), 1e-9);
  EXPECT_NE(formatTable(fe->result).find("velocity"), std::string::npos);
  EXPECT_NE(toHtml(fe->result, fe->inputs).find("state-v2"), std::string::npos);
}

// Velocity in the estimate's frame: a ground truth turned 30° and scaled (as an alignment finds
// it), errors drawn from the stated σ per axis of the estimate's frame → the diagonal NEES ≈ 3.
TEST(States, VelocityThroughTheAlignmentHasNeesDof) {
  io::GroundTruth gt = groundTruth();
  Alignment al;
  al.scale = 1.02;
  al.R = Eigen::AngleAxisd(30.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (Eigen::Vector3d& v : gt.velocity) v = al.scale * al.R * v;
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  const Eigen::Vector3d sigma(0.02, 0.01, 0.005);
  std::vector<io::StampedState> st;
  for (int k = 0; k < 4000; ++k) {
    const double t = 0.005 * k;
    io::StampedState s;
    s.t_ns = fromSec(100.0 + t);
    s.v = Eigen::Vector3d(std::cos(t), std::sin(t), 0.1) + sigma.cwiseProduct(Eigen::Vector3d(n(rng), n(rng), n(rng)));
    s.sigma.segment<3>(6) = sigma;
    st.push_back(s);
  }
  auto c = compareStates(st, gt, 0.0, 0.25, &al);
  ASSERT_TRUE(c.ok()) << c.status().message();
  // Linear interpolation of the 10 Hz truth leaves < 1 mm/s; the drawn errors dominate.
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(c->velocity.rmse(k), sigma(k), 0.1 * sigma(k));
  EXPECT_NEAR(c->velocity.nees_diagonal, 3.0, 0.3);
  // Without the alignment there is no velocity block (frames differ), only the speed.
  auto no_alignment = compareStates(st, gt, 0.0);
  ASSERT_TRUE(no_alignment.ok());
  EXPECT_TRUE(no_alignment->velocity.estimate.empty());
}

// A ground truth in the EuRoC layout whose biases are all zero (the hybrid renders write them so)
// has no bias estimates: the bias blocks are left out, not scored against zero.
TEST(States, AllZeroGroundTruthBiasesAreNotCompared) {
  io::GroundTruth gt = groundTruth();
  for (Eigen::Vector3d& b : gt.acc_bias) b.setZero();
  for (Eigen::Vector3d& b : gt.gyro_bias) b.setZero();
  std::vector<io::StampedState> st(1);
  st[0].t_ns = fromSec(105.0);
  st[0].b_a = Eigen::Vector3d(0.1, 0.1, 0.1);
  st[0].sigma.setConstant(0.01);
  auto c = compareStates(st, gt, 0.0);
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_FALSE(c->has_biases);
  EXPECT_TRUE(c->acc_bias.estimate.empty());
  EXPECT_TRUE(c->gyro_bias.estimate.empty());
  EXPECT_EQ(c->speed.estimate.size(), 1u);
  // The table says so (and a result without an association formats without reading past it).
  EvaluationResult r;
  r.states = *c;
  EXPECT_NE(formatTable(r).find("not compared"), std::string::npos);
}

}  // namespace
}  // namespace msvio::eval
